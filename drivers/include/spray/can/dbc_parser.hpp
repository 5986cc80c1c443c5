#pragma once
// Vector DBC text -> DbcDatabase. Configuration time only (allocates, throws DbcError).
// No packaged C++ DBC library exists, so this is the one place where hand-writing is right.
//
// Supported: VERSION, NS_, BS_, BU_, BO_, SG_ (Intel/Motorola, signed, M / m<n> multiplexing),
// CM_, BA_DEF_, BA_DEF_DEF_, BA_ (GenMsgCycleTime and any BO_ attribute), VAL_,
// SIG_VALTYPE_ (1 = float32, 2 = float64), extended ids (bit 31). Other sections that end in ';'
// (VAL_TABLE_, BO_TX_BU_, EV_, SIG_GROUP_, SG_MUL_VAL_, ...) are skipped. Extended
// multiplexing (m<n>M) is rejected.
#include <filesystem>
#include <string_view>

#include "spray/can/dbc.hpp"

namespace spray::can {

// Fuzz-friendly entry point: any input either returns a database or throws DbcError.
DbcDatabase parse_dbc(std::string_view text, std::string_view filename);

// Reads and parses a file; throws DbcError (line 0) if it cannot be read.
DbcDatabase load_dbc_file(const std::filesystem::path& path);

}  // namespace spray::can
