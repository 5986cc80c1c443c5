#include "spray_rig_dynamic_types.hpp"

#include <fastrtps/types/DynamicTypeBuilder.h>
#include <fastrtps/types/DynamicTypeBuilderFactory.h>
#include <fastrtps/types/DynamicTypeBuilderPtr.h>
#include <fastrtps/types/TypesBase.h>

#include <stdexcept>
#include <utility>
#include <vector>

namespace spray::fastdds_test {
namespace {

using namespace eprosima::fastrtps::types;

DynamicTypeBuilderFactory& factory() { return *DynamicTypeBuilderFactory::get_instance(); }

// The IDL's constants, by hand (spray_rig.idl).
constexpr uint32_t kMaxFaults = 16;       // const MAX_FAULTS
constexpr uint32_t kMaxSections = 64;     // const MAX_SECTIONS
constexpr uint32_t kShortNameBound = 23;  // typedef string<23> ShortName
constexpr uint32_t kLongTextBound = 95;   // string<95>

void check(ReturnCode_t rc, const std::string& what) {
  if (rc != ReturnCode_t::RETCODE_OK) throw std::runtime_error("dynamic type: " + what);
}

// Adds members in order, so member id = position = IDL order (the order they are serialised in).
class StructBuilder {
 public:
  explicit StructBuilder(const std::string& name) : b_(factory().create_struct_builder()) {
    if (!b_) throw std::runtime_error("dynamic type: cannot create struct " + name);
    check(b_->set_name(name), "set_name " + name);
    // @final: plain XCDR1 member layout, no headers (Cyclone's idlc, -x final and @final).
    check(b_->apply_annotation(ANNOTATION_EXTENSIBILITY_ID, "value", EXTENSIBILITY_FINAL),
          name + " @final");
  }
  StructBuilder& add(const std::string& member, DynamicType_ptr type) {
    check(b_->add_member(next_, member, std::move(type)), "add_member " + member);
    ++next_;
    return *this;
  }
  StructBuilder& key(const std::string& member, DynamicType_ptr type, bool keyed) {
    const MemberId id = next_;
    add(member, std::move(type));
    if (keyed)
      check(b_->apply_annotation_to_member(id, ANNOTATION_KEY_ID, "value", "true"),
            member + " @key");
    return *this;
  }
  DynamicType_ptr build() {
    DynamicType_ptr t = b_->build();
    if (!t) throw std::runtime_error("dynamic type: build failed");
    return t;
  }

 private:
  DynamicTypeBuilder_ptr b_;
  MemberId next_ = 0;
};

DynamicType_ptr short_name() { return factory().create_string_type(kShortNameBound); }
DynamicType_ptr long_text() { return factory().create_string_type(kLongTextBound); }
DynamicType_ptr f64() { return factory().create_float64_type(); }
DynamicType_ptr i64() { return factory().create_int64_type(); }
DynamicType_ptr u64() { return factory().create_uint64_type(); }
DynamicType_ptr u32() { return factory().create_uint32_type(); }
DynamicType_ptr octet() { return factory().create_byte_type(); }
DynamicType_ptr boolean() { return factory().create_bool_type(); }
DynamicType_ptr f64_sections() {
  DynamicTypeBuilder_ptr a = factory().create_array_builder(f64(), {kMaxSections});
  if (!a) throw std::runtime_error("dynamic type: cannot create double[MAX_SECTIONS]");
  return a->build();
}
DynamicType_ptr u16_sections() {
  DynamicTypeBuilder_ptr a = factory().create_array_builder(factory().create_uint16_type(), {kMaxSections});
  if (!a) throw std::runtime_error("dynamic type: cannot create unsigned short[MAX_SECTIONS]");
  return a->build();
}

}  // namespace

DynamicType_ptr make_telemetry_type(bool keyed) {
  StructBuilder s(kTelemetryTypeName);
  s.key("rig_id", short_name(), keyed).add("t_ns", i64());
  for (const char* m : {"p_raw_bar", "p_filt_bar", "p_set_bar", "p_true_bar", "speed_mps",
                        "speed_filt_mps", "target_rate_lpha", "applied_rate_lpha", "valve_cmd_v",
                        "observer_x_deg", "observer_xd_deg", "measured_x_deg"})
    s.add(m, f64());
  s.add("sections_cmd_mask", u64()).add("sections_fb_mask", u64()).add("active_faults", u32());
  s.add("state", octet()).add("setpoint_status", octet()).add("controller", short_name());
  return s.build();
}

DynamicType_ptr make_status_type(bool keyed) {
  StructBuilder fault("spray_rig::FaultEntry");
  fault.add("name", short_name()).add("active", boolean()).add("count", u32());
  DynamicTypeBuilder_ptr faults = factory().create_array_builder(fault.build(), {kMaxFaults});
  if (!faults) throw std::runtime_error("dynamic type: cannot create FaultEntry[16]");

  StructBuilder outcome("spray_rig::CommandOutcome");
  outcome.add("sequence_no", u32()).add("accepted", boolean()).add("reason", long_text());

  StructBuilder s(kStatusTypeName);
  s.key("rig_id", short_name(), keyed).add("t_ns", i64()).add("state", octet());
  s.add("state_name", short_name()).add("active_faults", u32()).add("fault_count", octet());
  s.add("faults", faults->build()).add("transitions", u32());
  for (const char* m : {"cycles", "overruns", "skipped_cycles"}) s.add(m, u64());
  for (const char* m : {"latency_p50_us", "latency_p99_us", "latency_max_us"}) s.add(m, f64());
  s.add("loop_heap_allocations", u64());
  for (const char* m : {"can_rx", "can_tx", "can_tx_dropped", "can_error_frames", "can_bus_off",
                        "can_reopens", "decode_rejects"})
    s.add(m, u64());
  s.add("can_state", octet());
  s.add("config_identity", long_text()).add("version", short_name());
  s.add("target_rate_lpha", f64()).add("p_set_bar", f64());
  s.add("spray_on", boolean()).add("manual_pressure", boolean()).add("controller", short_name());
  s.add("last_command", outcome.build());
  s.add("setpoint_status", octet()).add("hold_speed_min_mps", f64()).add("hold_speed_max_mps", f64());
  // Job totals and the rate display's minimum speed
  for (const char* m : {"job_area_ha", "job_volume_l", "job_spraying_s", "rate_min_speed_mps"})
    s.add(m, f64());
  // Section valves' learnt timing
  s.add("section_count", octet());
  for (const char* m : {"section_open_s", "section_close_s", "section_open_unc_s",
                        "section_close_unc_s", "section_open_first_s", "section_close_first_s"})
    s.add(m, f64_sections());
  s.add("section_slowed_mask", u64()).add("section_deadline_short_mask", u64());
  s.add("section_lead_open_s", f64()).add("section_lead_close_s", f64());
  // Speed fusion
  s.add("speed_fusion_active", boolean());
  for (const char* m : {"speed_slip", "speed_slip_sigma", "speed_fused_mps", "speed_fused_sigma_mps"})
    s.add(m, f64());
  s.add("speed_ground_source", octet()).add("speed_ground_age_s", f64());
  s.add("speed_ground_dropout", boolean()).add("speed_sources_disagree", boolean());
  // Field job: time-tagged commands
  s.add("timed_section_lead_s", f64()).add("timed_rate_lead_s", f64());
  s.add("timed_pending", u32()).add("timed_late", u32());
  // Section valves' learnt dead time, the return valve's learnt delay
  for (const char* m : {"section_open_dead_s", "section_close_dead_s", "section_open_dead_lo_s",
                        "section_open_dead_hi_s", "section_close_dead_lo_s", "section_close_dead_hi_s"})
    s.add(m, f64_sections());
  s.add("section_open_dead_onsets", u16_sections()).add("section_close_dead_onsets", u16_sections());
  s.add("section_dead_told", boolean());
  s.add("return_delay_lower_s", f64()).add("return_delay_raise_s", f64());
  s.add("return_delay_lower_samples", u32()).add("return_delay_raise_samples", u32());
  s.add("return_delay_lower_identified_s", f64()).add("return_delay_raise_identified_s", f64());
  return s.build();
}

}  // namespace spray::fastdds_test
