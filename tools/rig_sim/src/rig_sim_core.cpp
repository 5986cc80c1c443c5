#include <cmath>
#include <stdexcept>

#include "spray/rig_sim/rig_sim.hpp"

namespace spray::rigsim {

std::vector<can::CanFilter> daemon_filters(const can::DbcDatabase& db, const std::string& daemon_node) {
  std::vector<can::CanFilter> f;
  for (const auto& m : db.messages) {
    if (m.transmitter != daemon_node) continue;
    f.push_back(m.extended ? can::CanFilter::exact_ext(m.id) : can::CanFilter::exact_std(m.id));
  }
  if (f.empty())
    throw std::invalid_argument("--daemon-node: the DBC has no message transmitted by node '" +
                                daemon_node + "'");
  return f;
}

StatusTap::StatusTap(can::CanBus& inner, const can::DbcDatabase& db,
                     const can::RigStatusConfig& status)
    : inner_(inner), codec_(db, status) {}

std::size_t StatusTap::receive(std::span<can::CanFrame> out) {
  const std::size_t n = inner_.receive(out);
  for (std::size_t i = 0; i < n; ++i) {
    const can::CanFrame& f = out[i];
    if (f.error || !codec_.message().matches(f)) continue;
    can::RigStatus s{};
    if (codec_.decode(f, s) != can::DecodeResult::Accepted) {
      ++status_rejects_;
      continue;
    }
    if (status_frames_++ == 0) first_status_ns_ = f.timestamp_ns;
    last_ = s;
    set_point_bar_ = s.set_point_bar;  // NaN ("not available") = no set point in force
  }
  return n;
}

RigSimCore::RigSimCore(const sim::SimConfig& sim, const can::DbcDatabase& db,
                       const can::RigStatusConfig& status, can::CanBus& bus,
                       const sim::Scenario* scenario, double duration_s, double dt_s)
    : tap_(bus, db, status), world_(sim, db, tap_, scenario, duration_s, dt_s) {
  if (scenario != nullptr) player_.emplace(*scenario);
}

void RigSimCore::cycle(int64_t now_ns) noexcept {
  tap_.service(now_ns);
  world_.step(now_ns);
  ++cycles_;
  const double t = world_.time_s(now_ns);
  bool spray_on = true;
  double target = std::nan("");
  if (player_) {
    // The figures cover the scenario; the rig may run on after it (fault phases of a HIL test).
    if (t > player_->duration_s()) return;
    const sim::ScenarioSample s = player_->at(t);
    spray_on = s.spray_on;
    target = s.target_rate_l_per_ha;
  }
  world_.record(now_ns, tap_.set_point_bar(), spray_on, target);
  ++recorded_;
}

}  // namespace spray::rigsim
