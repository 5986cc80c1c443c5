#pragma once
// An in-process CAN bus for the simulator and tests: a hub with named endpoints, each a CanBus.
// A frame sent on one endpoint is delivered to every other endpoint (and to the tap), stamped
// with the hub's caller-supplied time, so runs are deterministic under a simulated clock.
//
// Single-threaded: the hub and all its endpoints are used from one thread (the simulator steps
// nodes and daemon from one loop). No locks, no atomics. Endpoints are owned by the hub and
// live as long as it does.
//
// Config time (may allocate, may throw): constructor, endpoint(), set_tap(), drop_id().
// Run time (no allocation, never throws): send, receive, service, set_time_ns, set_state,
// set_link_down, and the endpoint queries.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "spray/can/can_bus.hpp"
#include "spray/can/can_filter.hpp"
#include "spray/can/can_frame.hpp"

namespace spray::can {

class VirtualCanBus;

struct VirtualEndpointConfig {
  std::vector<CanFilter> filters;      // empty: receive every id (as a SocketCAN socket)
  bool receive_own_messages = false;   // CAN_RAW_RECV_OWN_MSGS
  bool error_frames = true;            // deliver the hub's state error frames
  std::size_t queue_capacity = 0;      // 0: the hub's default
};

class VirtualCanEndpoint final : public CanBus {
 public:
  VirtualCanEndpoint(const VirtualCanEndpoint&) = delete;
  VirtualCanEndpoint& operator=(const VirtualCanEndpoint&) = delete;

  SendResult send(const CanFrame& frame) override;
  std::size_t receive(std::span<CanFrame> out) override;
  BusState state() const override;
  const CanBusStats& stats() const override { return stats_; }
  // After the hub's link came back up: flushes and counts a reopen (like SocketCanBus).
  void service(int64_t now_ns) override;

  const std::string& name() const { return name_; }
  std::size_t pending() const { return size_; }

 private:
  friend class VirtualCanBus;
  VirtualCanEndpoint(VirtualCanBus& hub, std::string name, VirtualEndpointConfig config,
                     std::size_t capacity);
  void deliver(const CanFrame& frame);  // called by the hub; full queue -> rx_overflow

  VirtualCanBus& hub_;
  std::string name_;
  VirtualEndpointConfig config_;
  // Hand-written ring: single-threaded, fixed capacity, no allocation (an SPSC queue would add
  // atomics for nothing).
  std::vector<CanFrame> ring_;
  std::size_t head_ = 0;
  std::size_t size_ = 0;
  CanBusStats stats_{};
  bool was_down_ = false;
};

class VirtualCanBus {
 public:
  // Sender of a tapped frame: the endpoint's name.
  using Tap = std::function<void(const CanFrame& frame, std::string_view sender)>;

  explicit VirtualCanBus(std::size_t default_queue_capacity = 1024);
  VirtualCanBus(const VirtualCanBus&) = delete;
  VirtualCanBus& operator=(const VirtualCanBus&) = delete;
  ~VirtualCanBus();

  // Creates an endpoint; names must be unique and non-empty (std::invalid_argument).
  VirtualCanEndpoint& endpoint(std::string name, VirtualEndpointConfig config = {});
  // Receives every frame that goes on the wire, after the drop faults (e.g. a LogRecorder).
  void set_tap(Tap tap) { tap_ = std::move(tap); }

  void set_time_ns(int64_t t_ns) { time_ns_ = t_ns; }
  int64_t time_ns() const { return time_ns_; }

  // --- fault hooks (tests, sim scenarios) ---
  // Frames of this id are lost on the wire (sender still sees Ok). Capacity fixed at 64 ids.
  void drop_id(uint32_t id, bool extended, bool drop = true);
  // Controller state of every endpoint: delivers the matching error frame to all endpoints.
  // BusOff also stops transmission (send returns Down). Down is the same as set_link_down(true).
  void set_state(BusState state);
  // Link down: sends return Down, nothing is delivered, endpoints report Down and drop their
  // queued frames; when it comes back up, each endpoint's service() counts a reopen.
  void set_link_down(bool down);
  bool link_down() const { return link_down_; }
  BusState wire_state() const { return wire_state_; }

  std::size_t endpoint_count() const { return endpoints_.size(); }
  uint64_t frames_on_wire() const { return frames_on_wire_; }
  uint64_t frames_dropped_by_fault() const { return frames_dropped_by_fault_; }

 private:
  friend class VirtualCanEndpoint;
  SendResult transmit(VirtualCanEndpoint& sender, const CanFrame& frame);
  bool dropped_by_fault(const CanFrame& frame) const;

  std::size_t default_capacity_;
  std::vector<std::unique_ptr<VirtualCanEndpoint>> endpoints_;
  struct DroppedId {
    uint32_t id;
    bool extended;
  };
  std::vector<DroppedId> dropped_ids_;
  Tap tap_;
  int64_t time_ns_ = 0;
  BusState wire_state_ = BusState::Active;
  bool link_down_ = false;
  uint64_t frames_on_wire_ = 0;
  uint64_t frames_dropped_by_fault_ = 0;
};

}  // namespace spray::can
