// hal::CanBus over Linux SocketCAN (CAN_RAW): one non-blocking raw socket bound to one interface.
//
// Contract (on top of hal::CanBus):
//   open()     setup: kInvalid for an empty/too long name or an interface that does not exist
//              (last_error() names it), kNotSupported when the kernel has no SocketCAN, kIoError
//              for other socket failures. Installs the receive filters (none = accept every data
//              frame) and an error filter for bus-off, controller (passive/warning/active) and
//              restart indications.
//   send()     one write(); EAGAIN/ENOBUFS (socket or qdisc queue full) → kBusy at once, never a
//              wait; ENETDOWN/ENODEV/ENXIO → state kDown and kIoError. While down, send fails fast
//              with kIoError without touching the socket, except that at most once per
//              recovery_interval_ns it checks the interface and, when it is up again, reopens and
//              rebinds the socket (new ifindex after a delete/re-create included).
//   receive()  ppoll() for at most timeout_ns; error frames are consumed and update state(); RTR
//              frames (no place in CanFrame) are dropped and counted; kNoData on timeout.
//   state()    also runs the rate-limited recovery check when down.
// Extended ids ↔ CAN_EFF_FLAG ↔ CanFrame::extended. send/receive/state do not allocate.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "mwd/hal/can_bus.hpp"

struct can_frame;

namespace mwd::hal::linux_hal {

struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  ///< bits of id that must match (within 11 or 29 bits)
  bool extended = true;
};

struct SocketCanConfig {
  std::string iface;                        ///< e.g. "can0", "vcan0"
  std::array<CanFilter, 16> filters{};      ///< the first n_filters are used
  std::size_t n_filters = 0;                ///< 0: receive every data frame
  std::int64_t recovery_interval_ns = 200'000'000;  ///< down → check/reopen at most this often
  int sndbuf_bytes = 0;                     ///< SO_SNDBUF (0: kernel default)
  bool loopback = true;                     ///< CAN_RAW_LOOPBACK: other local sockets see our frames
};

class SocketCan final : public CanBus {
 public:
  SocketCan() = default;
  ~SocketCan() override;
  SocketCan(const SocketCan&) = delete;
  SocketCan& operator=(const SocketCan&) = delete;

  Status open(const SocketCanConfig& cfg);
  void close();

  Status send(const CanFrame& f) override;
  Status receive(CanFrame& f, std::int64_t timeout_ns) override;
  BusState state() override;

  const std::string& last_error() const { return error_; }
  std::uint64_t error_frames() const { return error_frames_; }
  std::uint64_t rtr_dropped() const { return rtr_dropped_; }
  std::uint64_t reopens() const { return reopens_; }
  int fd() const { return fd_; }

 private:
  Status open_socket();
  void mark_down();
  void try_recover();
  bool iface_up();  ///< SIOCGIFFLAGS IFF_UP, through an AF_UNIX control socket

  SocketCanConfig cfg_;
  int fd_ = -1;
  int ctl_fd_ = -1;
  BusState state_ = BusState::kDown;
  bool configured_ = false;
  std::int64_t last_recovery_ns_ = 0;
  std::uint64_t error_frames_ = 0;
  std::uint64_t rtr_dropped_ = 0;
  std::uint64_t reopens_ = 0;
  std::string error_;
};

namespace socketcan {
/// errno of a failed write() → Status (EAGAIN/EWOULDBLOCK/ENOBUFS → kBusy, down → kIoError).
Status send_errno_status(int err, bool& down);
/// The bus state an error frame announces (can_id with CAN_ERR_FLAG, data[1] the controller
/// status byte); `current` when it says nothing about the state (e.g. only a warning level).
BusState state_from_error_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t dlc,
                                BusState current);
/// Frame ↔ struct can_frame. to_can: kInvalid for an id beyond 11/29 bits or dlc > 8.
Status to_can(const CanFrame& f, can_frame& out);
/// false for error or RTR frames (not data).
bool from_can(const can_frame& in, CanFrame& out);
}  // namespace socketcan

}  // namespace mwd::hal::linux_hal
