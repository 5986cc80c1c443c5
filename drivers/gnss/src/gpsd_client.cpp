#include "spray/gnss/gpsd_client.hpp"

#include <gps.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <thread>

#include "gps_conversion.hpp"

namespace spray::gnss {

struct GpsdClient::Impl {
  gps_data_t data{};
  bool open = false;
};

GpsdClient::GpsdClient(Options options)
    : impl_(std::make_unique<Impl>()), options_(std::move(options)), backoff_(options_.reconnect_min) {
  try_connect();
}

GpsdClient::~GpsdClient() {
  if (impl_->open) {
    gps_stream(&impl_->data, WATCH_DISABLE, nullptr);
    gps_close(&impl_->data);
  }
}

bool GpsdClient::connected() const { return impl_->open; }

bool GpsdClient::try_connect() {
  next_try_ = std::chrono::steady_clock::now() + backoff_;
  std::memset(&impl_->data, 0, sizeof(impl_->data));
  if (gps_open(options_.host.c_str(), options_.port.c_str(), &impl_->data) != 0) {
    last_error_ = "gpsd " + options_.host + ":" + options_.port + ": " + gps_errstr(errno);
    backoff_ = std::min(backoff_ * 2, options_.reconnect_max);
    return false;
  }
  if (gps_stream(&impl_->data, WATCH_ENABLE | WATCH_JSON, nullptr) != 0) {
    last_error_ = "gpsd " + options_.host + ":" + options_.port + ": WATCH refused";
    gps_close(&impl_->data);
    backoff_ = std::min(backoff_ * 2, options_.reconnect_max);
    return false;
  }
  impl_->open = true;
  backoff_ = options_.reconnect_min;
  ++connects_;
  return true;
}

void GpsdClient::drop(const std::string& why) {
  last_error_ = why;
  if (impl_->open) {
    gps_close(&impl_->data);
    impl_->open = false;
    ++disconnects_;
  }
  next_try_ = std::chrono::steady_clock::now() + backoff_;
}

std::optional<GnssFix> GpsdClient::poll(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const auto now = std::chrono::steady_clock::now();
    if (now >= deadline) return std::nullopt;
    if (!impl_->open) {
      if (now >= next_try_ && try_connect()) continue;
      std::this_thread::sleep_until(std::min(deadline, next_try_));
      continue;
    }
    const auto left_us = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now).count();
    if (!gps_waiting(&impl_->data, static_cast<int>(std::max<int64_t>(left_us, 1)))) {
      // gps_waiting is false on timeout and on a socket error; a read tells them apart only
      // when data is there, so the timeout returns and a dead socket is found by gps_read below.
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      continue;
    }
    if (gps_read(&impl_->data, nullptr, 0) <= 0) {
      drop("gpsd " + options_.host + ":" + options_.port + ": connection lost");
      continue;
    }
    const double gst_eph = detail::eph_from_gst(impl_->data.set, impl_->data.gst);
    if (std::isfinite(gst_eph)) {
      gst_eph_m_ = gst_eph;
      gst_at_ = std::chrono::steady_clock::now();
      continue;
    }
    if (auto fix = detail::fix_from_report(impl_->data.set, impl_->data.fix)) {
      // GST comes before the epoch's TPV (it ends nothing): use it when it is that recent.
      if (fix->has_position() && std::chrono::steady_clock::now() - gst_at_ < options_.gst_max_age)
        fix->eph_m = gst_eph_m_;
      return fix;
    }
  }
}

}  // namespace spray::gnss
