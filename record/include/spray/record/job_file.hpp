#pragma once
// The [job], [product] and [crop] tables of the job file: what the record (EU 2023/564) needs to
// know before spraying starts. The field job's loader owns the rest of the file.
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

#include <toml++/toml.h>


namespace spray::record {

// "file:line:column: key: message", like the daemon's ConfigError.
class JobFileError : public std::invalid_argument {
 public:
  JobFileError(std::string location, std::string key, const std::string& message);
  const std::string& location() const noexcept { return location_; }
  const std::string& key() const noexcept { return key_; }

 private:
  std::string location_;
  std::string key_;
};

struct ProductInfo {
  std::string name;
  std::string authorisation_number;  // the member state's authorisation of the product
  double dose_per_ha = 0.0;          // product quantity per ha at the job's target rate
  std::string dose_unit = "l";       // "l" | "kg"
};

struct CropInfo {
  std::string eppo_code;    // EPPO code of the crop, e.g. "TRZAW"
  std::optional<int> bbch;  // growth stage 0..99 where relevant
};

struct JobInfo {
  std::string id;
  std::string rig_id;  // empty: the caller fills in the daemon's rig id
  std::string field_name;
  std::string parcel_id;  // optional: the IACS/LPIS parcel identifier of the geospatial aid application
  std::string operator_name;
  double target_rate_lpha = 0.0;
  ProductInfo product;
  CropInfo crop;
};

// Reads [job], [product], [crop] from a parsed document. source_name is used in error messages
// when a node carries no path of its own. Throws JobFileError on the first missing or malformed
// required field, or on a key the tables do not know; never returns a half-filled JobInfo.
JobInfo parse_job_tables(const toml::table& root, std::string_view source_name);
// Parses the file (TOML syntax errors also come as JobFileError) and calls parse_job_tables.
JobInfo load_job_file(const std::string& path);
JobInfo parse_job_text(std::string_view text, std::string_view source_name);

}  // namespace spray::record
