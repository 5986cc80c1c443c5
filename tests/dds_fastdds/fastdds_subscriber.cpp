// fastdds-spray-subscriber: a Fast DDS 2.9 participant that subscribes to spray-rigd's Telemetry
// and Status through hand-built dynamic types (spray_rig_dynamic_types.cpp) and writes what it
// received, at full precision, for fastdds_interop_test.py to compare with the daemon's own files.
//
//   fastdds-spray-subscriber --profile fastdds_loopback.xml --domain D --rig-id ID
//       --telemetry-out t.csv --status-out s.jsonl [--ready-file F] [--timeout S]
//
// --type-info, --keyless and --xcdr2 undo one of the settings a Fast DDS reader needs to meet
// spray-rigd (docs/dds-interop.md), to show what each one is for.
//
// Exits after the daemon's final Status (state "stopped") or after --timeout; 0 when it received
// both topics, 1 otherwise, 2 on a bad command line or set-up failure.
#include <CLI/CLI.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastrtps/types/DynamicData.h>
#include <fastrtps/types/DynamicDataFactory.h>
#include <fastrtps/types/DynamicPubSubType.h>
#include <fastrtps/types/DynamicTypeBuilderFactory.h>
#include <nlohmann/json.hpp>

#include <time.h>

#include <atomic>
#include <chrono>
#include <cinttypes>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "spray_rig_dynamic_types.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
namespace types = eprosima::fastrtps::types;

// spray-rigd's topic names (daemon/dds: kTelemetryTopic, kStatusTopic).
constexpr const char* kTelemetryTopic = "spray_rig/Telemetry";
constexpr const char* kStatusTopic = "spray_rig/Status";

int64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

const char* kTelemetryDoubles[] = {"p_raw_bar",        "p_filt_bar",       "p_set_bar",
                                   "p_true_bar",       "speed_mps",        "speed_filt_mps",
                                   "target_rate_lpha", "applied_rate_lpha", "valve_cmd_v",
                                   "observer_x_deg",   "observer_xd_deg",  "measured_x_deg"};

double f64(types::DynamicData& d, const char* m) {
  return d.get_float64_value(d.get_member_id_by_name(m));
}
uint32_t u32(types::DynamicData& d, const char* m) {
  return d.get_uint32_value(d.get_member_id_by_name(m));
}
uint64_t u64(types::DynamicData& d, const char* m) {
  return d.get_uint64_value(d.get_member_id_by_name(m));
}
unsigned octet(types::DynamicData& d, const char* m) {
  return d.get_byte_value(d.get_member_id_by_name(m));
}
bool boolean(types::DynamicData& d, const char* m) {
  return d.get_bool_value(d.get_member_id_by_name(m));
}
std::string str(types::DynamicData& d, const char* m) {
  return d.get_string_value(d.get_member_id_by_name(m));
}

// One line per sample, doubles with 17 significant digits (they round-trip exactly).
std::string telemetry_row(types::DynamicData& d, int64_t arrival_ns) {
  std::string row = std::to_string(d.get_int64_value(d.get_member_id_by_name("t_ns"))) + "," +
                    std::to_string(arrival_ns);
  char buf[40];
  for (const char* m : kTelemetryDoubles) {
    std::snprintf(buf, sizeof buf, ",%.17g", f64(d, m));
    row += buf;
  }
  for (const char* m : {"sections_cmd_mask", "sections_fb_mask"}) row += "," + std::to_string(u64(d, m));
  row += "," + std::to_string(u32(d, "active_faults"));
  row += "," + std::to_string(octet(d, "state")) + "," + std::to_string(octet(d, "setpoint_status"));
  row += "," + str(d, "controller");
  return row;
}

std::string telemetry_header() {
  std::string h = "t_ns,arrival_ns";
  for (const char* m : kTelemetryDoubles) h += std::string(",") + m;
  return h + ",sections_cmd_mask,sections_fb_mask,active_faults,state,setpoint_status,controller";
}

nlohmann::ordered_json status_json(types::DynamicData& d, int64_t arrival_ns) {
  nlohmann::ordered_json j;  // NaN (unknown hold speeds) dumps as null
  j["arrival_ns"] = arrival_ns;
  j["rig_id"] = str(d, "rig_id");
  j["t_ns"] = d.get_int64_value(d.get_member_id_by_name("t_ns"));
  j["state"] = octet(d, "state");
  j["state_name"] = str(d, "state_name");
  j["active_faults"] = u32(d, "active_faults");
  j["fault_count"] = octet(d, "fault_count");
  types::DynamicData* faults = d.loan_value(d.get_member_id_by_name("faults"));
  auto list = nlohmann::ordered_json::array();
  for (uint32_t i = 0; faults != nullptr && i < faults->get_item_count(); ++i) {
    types::DynamicData* e = faults->loan_value(i);
    if (e == nullptr) break;
    list.push_back({{"name", str(*e, "name")}, {"active", boolean(*e, "active")},
                    {"count", u32(*e, "count")}});
    faults->return_loaned_value(e);
  }
  if (faults != nullptr) d.return_loaned_value(faults);
  j["faults"] = std::move(list);
  j["transitions"] = u32(d, "transitions");
  for (const char* m : {"cycles", "overruns", "skipped_cycles"}) j[m] = u64(d, m);
  for (const char* m : {"latency_p50_us", "latency_p99_us", "latency_max_us"}) j[m] = f64(d, m);
  j["loop_heap_allocations"] = u64(d, "loop_heap_allocations");
  for (const char* m : {"can_rx", "can_tx", "can_tx_dropped", "can_error_frames", "can_bus_off",
                        "can_reopens", "decode_rejects"})
    j[m] = u64(d, m);
  j["can_state"] = octet(d, "can_state");
  j["config_identity"] = str(d, "config_identity");
  j["version"] = str(d, "version");
  j["target_rate_lpha"] = f64(d, "target_rate_lpha");
  j["p_set_bar"] = f64(d, "p_set_bar");
  j["spray_on"] = boolean(d, "spray_on");
  j["manual_pressure"] = boolean(d, "manual_pressure");
  j["controller"] = str(d, "controller");
  types::DynamicData* lc = d.loan_value(d.get_member_id_by_name("last_command"));
  if (lc != nullptr) {
    j["last_command"] = {{"sequence_no", u32(*lc, "sequence_no")},
                         {"accepted", boolean(*lc, "accepted")},
                         {"reason", str(*lc, "reason")}};
    d.return_loaned_value(lc);
  }
  j["setpoint_status"] = octet(d, "setpoint_status");
  j["hold_speed_min_mps"] = f64(d, "hold_speed_min_mps");
  j["hold_speed_max_mps"] = f64(d, "hold_speed_max_mps");
  // Job totals
  for (const char* m : {"job_area_ha", "job_volume_l", "job_spraying_s", "rate_min_speed_mps"})
    j[m] = f64(d, m);
  // The return valve's delays: scalars after the section arrays, so they read right only if every
  // member before them (the unsigned short arrays too) has the IDL's layout.
  for (const char* m : {"return_delay_lower_s", "return_delay_raise_s", "return_delay_lower_identified_s",
                        "return_delay_raise_identified_s"})
    j[m] = f64(d, m);
  for (const char* m : {"return_delay_lower_samples", "return_delay_raise_samples"}) j[m] = u32(d, m);
  return j;
}

struct Collected {
  std::mutex mutex;
  std::condition_variable cv;
  std::vector<std::string> telemetry;
  std::vector<std::string> status;
  uint64_t other_rig = 0;
  bool stopped = false;  // the daemon's final Status arrived
};

class Listener : public fdds::DataReaderListener {
 public:
  Listener(const char* topic, bool is_status, types::DynamicType_ptr type, std::string rig_id,
           Collected& out)
      : topic_(topic), is_status_(is_status), type_(std::move(type)), rig_id_(std::move(rig_id)),
        out_(out) {}

  void on_data_available(fdds::DataReader* reader) override {
    types::DynamicData* d = types::DynamicDataFactory::get_instance()->create_data(type_);
    fdds::SampleInfo info;
    while (reader->take_next_sample(d, &info) == ReturnCode_t::RETCODE_OK) {
      const int64_t arrival = monotonic_ns();
      if (!info.valid_data) continue;
      if (str(*d, "rig_id") != rig_id_) {
        std::lock_guard lock(out_.mutex);
        ++out_.other_rig;
        continue;
      }
      if (is_status_) {
        const auto j = status_json(*d, arrival);
        std::lock_guard lock(out_.mutex);
        out_.status.push_back(j.dump());
        if (j["state_name"] == "stopped") out_.stopped = true;
      } else {
        std::string row = telemetry_row(*d, arrival);
        std::lock_guard lock(out_.mutex);
        out_.telemetry.push_back(std::move(row));
      }
    }
    types::DynamicDataFactory::get_instance()->delete_data(d);
    out_.cv.notify_all();
  }

  void on_subscription_matched(fdds::DataReader*,
                               const fdds::SubscriptionMatchedStatus& s) override {
    std::fprintf(stderr, "fastdds-subscriber: %s: %s a writer (now %d)\n", topic_,
                 s.current_count_change > 0 ? "matched" : "lost", s.current_count);
  }

  void on_requested_incompatible_qos(fdds::DataReader*,
                                     const fdds::RequestedIncompatibleQosStatus& s) override {
    std::fprintf(stderr, "fastdds-subscriber: %s: incompatible QoS, policy id %u\n", topic_,
                 static_cast<unsigned>(s.last_policy_id));
  }

 private:
  const char* topic_;
  bool is_status_;
  types::DynamicType_ptr type_;
  std::string rig_id_;
  Collected& out_;
};

bool write_lines(const std::string& path, const std::string& header,
                 const std::vector<std::string>& lines) {
  std::ofstream f(path);
  if (!header.empty()) f << header << '\n';
  for (const auto& l : lines) f << l << '\n';
  return static_cast<bool>(f);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Fast DDS subscriber of spray-rigd's Telemetry and Status (interop test)"};
  std::string profile, rig_id, telemetry_out, status_out, ready_file;
  uint32_t domain = 0;
  double timeout_s = 30;
  bool type_info = false, keyless = false, xcdr2 = false;
  app.add_option("--profile", profile, "Fast DDS XML profile file (participant transports)")
      ->required()->check(CLI::ExistingFile);
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232));
  app.add_option("--rig-id", rig_id, "only samples of this rig")->required();
  app.add_option("--telemetry-out", telemetry_out, "CSV of the received Telemetry")->required();
  app.add_option("--status-out", status_out, "JSON lines of the received Status")->required();
  app.add_option("--ready-file", ready_file, "created once the readers exist");
  app.add_option("--timeout", timeout_s, "give up after S seconds")->check(CLI::Range(0.1, 600.0));
  app.add_flag("--type-info", type_info,
               "Telemetry only: announce Fast DDS's own XTypes type information (its default)");
  app.add_flag("--keyless", keyless, "declare rig_id without @key");
  app.add_flag("--xcdr2", xcdr2, "request the XCDR2 data representation only");
  CLI11_PARSE(app, argc, argv);

  auto* dpf = fdds::DomainParticipantFactory::get_instance();
  if (dpf->load_XML_profiles_file(profile) != ReturnCode_t::RETCODE_OK) {
    std::fprintf(stderr, "fastdds-subscriber: %s: cannot load the XML profile\n", profile.c_str());
    return 2;
  }
  fdds::DomainParticipant* participant =
      dpf->create_participant_with_profile(domain, "spray_rig_loopback");
  if (participant == nullptr) {
    std::fprintf(stderr, "fastdds-subscriber: cannot create a participant in domain %u\n", domain);
    return 2;
  }
  Collected got;
  int rc = 2;
  {
    const types::DynamicType_ptr telemetry_type =
        spray::fastdds_test::make_telemetry_type(!keyless);
    const types::DynamicType_ptr status_type = spray::fastdds_test::make_status_type(!keyless);
    fdds::TypeSupport telemetry_ts(new types::DynamicPubSubType(telemetry_type));
    fdds::TypeSupport status_ts(new types::DynamicPubSubType(status_type));
    // Fast DDS 2.9 would announce its own XTypes TypeInformation and match only on equal type
    // hashes, which it computes differently from Cyclone: announce none and match by type name
    // (docs/dds-interop.md). Our side (idlc -t) announces none either.
    // --type-info only on Telemetry: for Status (an array of structs) Fast DDS 2.9.1 crashes
    // in DynamicTypeBuilderFactory::build_array_type_code while building its TypeObject.
    for (fdds::TypeSupport* ts : {&telemetry_ts, &status_ts}) {
      const bool announce = type_info && ts == &telemetry_ts;
      ts->get()->auto_fill_type_information(announce);
      ts->get()->auto_fill_type_object(announce);
    }
    if (telemetry_ts.register_type(participant) != ReturnCode_t::RETCODE_OK ||
        status_ts.register_type(participant) != ReturnCode_t::RETCODE_OK) {
      std::fprintf(stderr, "fastdds-subscriber: cannot register the types\n");
      return 2;
    }
    fdds::Topic* telemetry_topic = participant->create_topic(
        kTelemetryTopic, spray::fastdds_test::kTelemetryTypeName, fdds::TOPIC_QOS_DEFAULT);
    fdds::Topic* status_topic = participant->create_topic(
        kStatusTopic, spray::fastdds_test::kStatusTypeName, fdds::TOPIC_QOS_DEFAULT);
    fdds::Subscriber* sub = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (telemetry_topic == nullptr || status_topic == nullptr || sub == nullptr) {
      std::fprintf(stderr, "fastdds-subscriber: cannot create topics or subscriber\n");
      return 2;
    }
    // The daemon's writers: Telemetry best-effort volatile; Status reliable transient-local
    // keep-last 1. Deeper reader histories so a slow listener loses nothing.
    fdds::DataReaderQos tq = fdds::DATAREADER_QOS_DEFAULT;
    tq.reliability().kind = fdds::BEST_EFFORT_RELIABILITY_QOS;
    tq.durability().kind = fdds::VOLATILE_DURABILITY_QOS;
    tq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    tq.history().depth = 256;
    fdds::DataReaderQos sq = fdds::DATAREADER_QOS_DEFAULT;
    sq.reliability().kind = fdds::RELIABLE_RELIABILITY_QOS;
    sq.durability().kind = fdds::TRANSIENT_LOCAL_DURABILITY_QOS;
    sq.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
    sq.history().depth = 64;
    if (xcdr2)
      for (fdds::DataReaderQos* q : {&tq, &sq})
        q->type_consistency().representation.m_value = {fdds::XCDR2_DATA_REPRESENTATION};
    Listener tl(kTelemetryTopic, false, telemetry_type, rig_id, got);
    Listener sl(kStatusTopic, true, status_type, rig_id, got);
    fdds::DataReader* tr = sub->create_datareader(telemetry_topic, tq, &tl);
    fdds::DataReader* sr = sub->create_datareader(status_topic, sq, &sl);
    if (tr == nullptr || sr == nullptr) {
      std::fprintf(stderr, "fastdds-subscriber: cannot create the readers\n");
      return 2;
    }
    if (!ready_file.empty()) std::ofstream(ready_file) << "ready\n";

    {
      std::unique_lock lock(got.mutex);
      got.cv.wait_for(lock, std::chrono::duration<double>(timeout_s), [&] { return got.stopped; });
    }
    // Stop the listeners before the data they fill goes away.
    sub->delete_datareader(tr);
    sub->delete_datareader(sr);
    participant->delete_subscriber(sub);
    participant->delete_topic(telemetry_topic);
    participant->delete_topic(status_topic);

    std::lock_guard lock(got.mutex);
    const bool ok = write_lines(telemetry_out, telemetry_header(), got.telemetry) &&
                    write_lines(status_out, "", got.status);
    std::printf("fastdds-subscriber: telemetry=%zu status=%zu other_rig=%" PRIu64
                " final_status=%s\n",
                got.telemetry.size(), got.status.size(), got.other_rig,
                got.stopped ? "yes" : "no");
    rc = ok && !got.telemetry.empty() && !got.status.empty() ? 0 : 1;
  }
  dpf->delete_participant(participant);
  types::DynamicTypeBuilderFactory::delete_instance();
  types::DynamicDataFactory::delete_instance();
  return rc;
}
