#include "spray/can/virtual_can_bus.hpp"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "spray/can/can_error_frame.hpp"

namespace spray::can {

namespace {
constexpr std::size_t kMaxDroppedIds = 64;
}

// ---- endpoint ----------------------------------------------------------------------------

VirtualCanEndpoint::VirtualCanEndpoint(VirtualCanBus& hub, std::string name,
                                       VirtualEndpointConfig config, std::size_t capacity)
    : hub_(hub), name_(std::move(name)), config_(std::move(config)), ring_(capacity) {}

SendResult VirtualCanEndpoint::send(const CanFrame& frame) {
  if (was_down_ || frame.dlc > 8) {
    ++stats_.tx_dropped;
    return was_down_ ? SendResult::Down : SendResult::Dropped;
  }
  const SendResult r = hub_.transmit(*this, frame);
  if (r == SendResult::Ok) {
    ++stats_.tx_frames;
  } else {
    ++stats_.tx_dropped;
  }
  return r;
}

std::size_t VirtualCanEndpoint::receive(std::span<CanFrame> out) {
  if (was_down_) {
    return 0;
  }
  std::size_t n = 0;
  while (n < out.size() && size_ > 0) {
    out[n] = ring_[head_];
    head_ = (head_ + 1) % ring_.size();
    --size_;
    if (out[n].error) {  // counted as error_frames, like SocketCanBus
      (void)apply_error_frame(out[n], BusState::Active, stats_);  // counters; state() is the hub's
    } else {
      ++stats_.rx_frames;
    }
    ++n;
  }
  return n;
}

BusState VirtualCanEndpoint::state() const {
  if (hub_.link_down_ || was_down_) {
    return BusState::Down;
  }
  return hub_.wire_state_;  // the truth; the error frames carry it to readers as on SocketCAN
}

void VirtualCanEndpoint::service(int64_t /*now_ns*/) {
  if (was_down_ && !hub_.link_down_) {
    was_down_ = false;  // "reopened": fresh, empty queue
    head_ = 0;
    size_ = 0;
    ++stats_.reopens;
  }
}

void VirtualCanEndpoint::deliver(const CanFrame& frame) {
  if (was_down_) {
    return;
  }
  if (frame.error ? !config_.error_frames : !passes_filters(config_.filters, frame)) {
    return;
  }
  if (size_ == ring_.size()) {
    ++stats_.rx_overflow;  // as the kernel: the newest frame is lost
    return;
  }
  ring_[(head_ + size_) % ring_.size()] = frame;
  ++size_;
}

// ---- hub ---------------------------------------------------------------------------------

VirtualCanBus::VirtualCanBus(std::size_t default_queue_capacity)
    : default_capacity_(default_queue_capacity) {
  if (default_queue_capacity == 0) {
    throw std::invalid_argument("VirtualCanBus: default_queue_capacity must be > 0");
  }
  dropped_ids_.reserve(kMaxDroppedIds);
}

VirtualCanBus::~VirtualCanBus() = default;

VirtualCanEndpoint& VirtualCanBus::endpoint(std::string name, VirtualEndpointConfig config) {
  if (name.empty()) {
    throw std::invalid_argument("VirtualCanBus::endpoint: name must not be empty");
  }
  for (const auto& e : endpoints_) {
    if (e->name() == name) {
      throw std::invalid_argument("VirtualCanBus::endpoint: name '" + name + "' already used");
    }
  }
  for (std::size_t i = 0; i < config.filters.size(); ++i) {
    const std::string what = "VirtualCanBus endpoint '" + name + "' filters[" + std::to_string(i) + "]";
    validate_filter(config.filters[i], what.c_str());
  }
  const std::size_t capacity = config.queue_capacity != 0 ? config.queue_capacity : default_capacity_;
  // Not make_unique: the constructor is private to the hub.
  endpoints_.push_back(std::unique_ptr<VirtualCanEndpoint>(
      new VirtualCanEndpoint(*this, std::move(name), std::move(config), capacity)));
  return *endpoints_.back();
}

void VirtualCanBus::drop_id(uint32_t id, bool extended, bool drop) {
  auto it = std::find_if(dropped_ids_.begin(), dropped_ids_.end(),
                         [&](const DroppedId& d) { return d.id == id && d.extended == extended; });
  if (drop && it == dropped_ids_.end()) {
    if (dropped_ids_.size() == kMaxDroppedIds) {
      throw std::invalid_argument("VirtualCanBus::drop_id: more than 64 dropped ids");
    }
    dropped_ids_.push_back({id, extended});
  } else if (!drop && it != dropped_ids_.end()) {
    dropped_ids_.erase(it);
  }
}

bool VirtualCanBus::dropped_by_fault(const CanFrame& frame) const {
  return std::any_of(dropped_ids_.begin(), dropped_ids_.end(), [&](const DroppedId& d) {
    return !frame.error && d.id == frame.id && d.extended == frame.extended;
  });
}

void VirtualCanBus::set_state(BusState state) {
  if (state == BusState::Down) {
    set_link_down(true);
    return;
  }
  if (state == wire_state_) {
    return;
  }
  wire_state_ = state;
  CanFrame err = make_state_error_frame(state);
  err.timestamp_ns = time_ns_;
  for (auto& e : endpoints_) {
    e->deliver(err);
  }
}

void VirtualCanBus::set_link_down(bool down) {
  if (down && !link_down_) {
    for (auto& e : endpoints_) {
      e->was_down_ = true;  // socket "closed": queued frames are gone
      e->head_ = 0;
      e->size_ = 0;
    }
  }
  link_down_ = down;
}

SendResult VirtualCanBus::transmit(VirtualCanEndpoint& sender, const CanFrame& frame) {
  if (link_down_ || wire_state_ == BusState::BusOff) {
    return SendResult::Down;
  }
  CanFrame f = frame;
  f.timestamp_ns = time_ns_;
  if (f.remote) {
    f.data = {};
  }
  if (dropped_by_fault(f)) {
    ++frames_dropped_by_fault_;
    return SendResult::Ok;  // lost on the wire: the sender cannot tell
  }
  ++frames_on_wire_;
  if (tap_) {
    tap_(f, sender.name());
  }
  for (auto& e : endpoints_) {  // creation order: deterministic
    if (e.get() != &sender || e->config_.receive_own_messages) {
      e->deliver(f);
    }
  }
  return SendResult::Ok;
}

}  // namespace spray::can
