#pragma once
// spray_rig.idl's Telemetry and Status as Fast DDS dynamic types, built by hand in code: Debian
// packages Fast DDS 2.9 but its IDL code generator only as a Java tool (fastddsgen), and the
// point of this test is a second, independent reading of the IDL rather than reuse of ours.
#include <fastrtps/types/DynamicTypePtr.h>

#include <string>

namespace spray::fastdds_test {

// Type names as Cyclone's idlc registers them ("module::Struct"): DDS matches on the name.
inline const std::string kTelemetryTypeName = "spray_rig::Telemetry";
inline const std::string kStatusTypeName = "spray_rig::Status";

// @final structs, @key rig_id, members in IDL order (their member ids are 0, 1, 2, ...).
// keyed = false leaves out @key: only to show what a reader without it runs into.
eprosima::fastrtps::types::DynamicType_ptr make_telemetry_type(bool keyed = true);
eprosima::fastrtps::types::DynamicType_ptr make_status_type(bool keyed = true);

}  // namespace spray::fastdds_test
