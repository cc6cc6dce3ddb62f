#include "mwd/hal/linux/socketcan.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "mwd/hal/linux/linux_clock.hpp"

namespace mwd::hal::linux_hal {

namespace socketcan {

Status send_errno_status(int err, bool& down) {
  down = false;
  switch (err) {
    case EAGAIN:
#if EWOULDBLOCK != EAGAIN
    case EWOULDBLOCK:
#endif
    case ENOBUFS: return Status::kBusy;
    case ENETDOWN:
    case ENODEV:
    case ENXIO:
    case ENETUNREACH: down = true; return Status::kIoError;
    case EINVAL:
    case EMSGSIZE: return Status::kInvalid;
    default: return Status::kIoError;
  }
}

BusState state_from_error_frame(std::uint32_t can_id, const std::uint8_t* data, std::uint8_t dlc,
                                BusState current) {
  if (!(can_id & CAN_ERR_FLAG)) return current;
  if (can_id & CAN_ERR_BUSOFF) return BusState::kBusOff;
  BusState s = current;
  if (can_id & CAN_ERR_RESTARTED) s = BusState::kOk;
  if ((can_id & CAN_ERR_CRTL) && data && dlc >= 2) {
    const std::uint8_t c = data[1];
    if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
      s = BusState::kErrorPassive;
    } else if (c & CAN_ERR_CRTL_ACTIVE) {
      s = BusState::kOk;
    } else if ((c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) && s != BusState::kBusOff) {
      // Back from passive to warning (counters fell below 128): frames flow normally.
      s = BusState::kOk;
    }
  }
  return s;
}

Status to_can(const CanFrame& f, can_frame& out) {
  std::memset(&out, 0, sizeof out);
  if (f.dlc > CAN_MAX_DLEN) return Status::kInvalid;
  if (f.extended) {
    if (f.id > CAN_EFF_MASK) return Status::kInvalid;
    out.can_id = (f.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  } else {
    if (f.id > CAN_SFF_MASK) return Status::kInvalid;
    out.can_id = f.id & CAN_SFF_MASK;
  }
  out.len = f.dlc;
  std::memcpy(out.data, f.data.data(), f.dlc);
  return Status::kOk;
}

bool from_can(const can_frame& in, CanFrame& out) {
  if (in.can_id & (CAN_ERR_FLAG | CAN_RTR_FLAG)) return false;
  out.extended = (in.can_id & CAN_EFF_FLAG) != 0;
  out.id = out.extended ? (in.can_id & CAN_EFF_MASK) : (in.can_id & CAN_SFF_MASK);
  out.dlc = in.len <= CAN_MAX_DLEN ? in.len : static_cast<std::uint8_t>(CAN_MAX_DLEN);
  out.data = {};
  std::memcpy(out.data.data(), in.data, out.dlc);
  return true;
}

}  // namespace socketcan

SocketCan::~SocketCan() {
  close();
  if (ctl_fd_ >= 0) ::close(ctl_fd_);
}

bool SocketCan::iface_up() {
  // Any socket family whose ioctl falls back to dev_ioctl answers SIOCGIFFLAGS; AF_UNIX always
  // exists (a CAN_RAW socket does too on recent kernels, older ones refuse the ioctl).
  if (ctl_fd_ < 0) ctl_fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (ctl_fd_ < 0) return false;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, cfg_.iface.c_str(), IFNAMSIZ - 1);
  return ioctl(ctl_fd_, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP);
}

void SocketCan::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  state_ = BusState::kDown;
}

Status SocketCan::open(const SocketCanConfig& cfg) {
  close();
  configured_ = false;
  cfg_ = cfg;
  if (cfg_.iface.empty() || cfg_.iface.size() >= IFNAMSIZ) {
    error_ = "socketcan: bad interface name '" + cfg_.iface + "'";
    return Status::kInvalid;
  }
  if (cfg_.n_filters > cfg_.filters.size()) {
    error_ = "socketcan: too many filters";
    return Status::kInvalid;
  }
  if (if_nametoindex(cfg_.iface.c_str()) == 0) {
    error_ = "socketcan: no such interface '" + cfg_.iface + "'";
    return Status::kInvalid;
  }
  const Status s = open_socket();
  if (s == Status::kOk) configured_ = true;
  return s;
}

Status SocketCan::open_socket() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  state_ = BusState::kDown;
  const int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    error_ = std::string("socketcan: socket(PF_CAN): ") + std::strerror(e);
    return (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) ? Status::kNotSupported : Status::kIoError;
  }
  auto fail = [&](const char* what, Status st) {
    error_ = std::string("socketcan: ") + what + " on " + cfg_.iface + ": " + std::strerror(errno);
    ::close(fd);
    return st;
  };
  // Filters: data frames only (RTR excluded by the mask), standard/extended kept apart.
  std::array<can_filter, 16> f{};
  for (std::size_t i = 0; i < cfg_.n_filters; ++i) {
    const CanFilter& c = cfg_.filters[i];
    if (c.extended) {
      f[i].can_id = (c.id & CAN_EFF_MASK) | CAN_EFF_FLAG;
      f[i].can_mask = (c.mask & CAN_EFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    } else {
      f[i].can_id = c.id & CAN_SFF_MASK;
      f[i].can_mask = (c.mask & CAN_SFF_MASK) | CAN_EFF_FLAG | CAN_RTR_FLAG;
    }
  }
  if (cfg_.n_filters > 0 &&
      setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(),
                 static_cast<socklen_t>(cfg_.n_filters * sizeof(can_filter))) < 0)
    return fail("CAN_RAW_FILTER", Status::kIoError);
  const can_err_mask_t err_mask = CAN_ERR_BUSOFF | CAN_ERR_CRTL | CAN_ERR_RESTARTED;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof err_mask) < 0)
    return fail("CAN_RAW_ERR_FILTER", Status::kIoError);
  const int loop = cfg_.loopback ? 1 : 0;
  if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_LOOPBACK, &loop, sizeof loop) < 0)
    return fail("CAN_RAW_LOOPBACK", Status::kIoError);
  if (cfg_.sndbuf_bytes > 0 &&
      setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &cfg_.sndbuf_bytes, sizeof cfg_.sndbuf_bytes) < 0)
    return fail("SO_SNDBUF", Status::kIoError);
  const unsigned idx = if_nametoindex(cfg_.iface.c_str());
  if (idx == 0) {
    errno = ENODEV;
    return fail("if_nametoindex", Status::kInvalid);
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(idx);
  if (bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) return fail("bind", Status::kIoError);
  fd_ = fd;
  // Bound: the bus counts as up when the interface is.
  if (iface_up()) state_ = BusState::kOk;
  error_.clear();
  return Status::kOk;
}

void SocketCan::mark_down() {
  state_ = BusState::kDown;
  last_recovery_ns_ = monotonic_ns();
}

void SocketCan::try_recover() {
  if (!configured_ || state_ != BusState::kDown) return;
  const std::int64_t now = monotonic_ns();
  if (now - last_recovery_ns_ < cfg_.recovery_interval_ns) return;
  last_recovery_ns_ = now;
  if (!iface_up()) return;  // gone or still down
  // Up again: a new socket, bound to the (possibly new) ifindex, with no stale error queued.
  ++reopens_;
  if (open_socket() != Status::kOk) mark_down();
}

Status SocketCan::send(const CanFrame& f) {
  can_frame cf;
  if (socketcan::to_can(f, cf) != Status::kOk) return Status::kInvalid;
  if (state_ == BusState::kDown) {
    try_recover();
    if (state_ == BusState::kDown || fd_ < 0) return Status::kIoError;
  }
  const ssize_t n = ::write(fd_, &cf, sizeof cf);
  if (n == static_cast<ssize_t>(sizeof cf)) return Status::kOk;
  if (n >= 0) return Status::kIoError;
  bool down = false;
  const Status s = socketcan::send_errno_status(errno, down);
  if (down) mark_down();
  return s;
}

Status SocketCan::receive(CanFrame& f, std::int64_t timeout_ns) {
  if (state_ == BusState::kDown) {
    try_recover();
    if (state_ == BusState::kDown || fd_ < 0) return Status::kIoError;
  }
  const std::int64_t deadline = monotonic_ns() + (timeout_ns > 0 ? timeout_ns : 0);
  for (;;) {
    can_frame cf;
    const ssize_t n = ::read(fd_, &cf, sizeof cf);
    if (n == static_cast<ssize_t>(sizeof cf)) {
      if (cf.can_id & CAN_ERR_FLAG) {
        ++error_frames_;
        state_ = socketcan::state_from_error_frame(cf.can_id, cf.data, cf.len, state_);
        continue;
      }
      if (socketcan::from_can(cf, f)) return Status::kOk;
      ++rtr_dropped_;
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      const int e = errno;
      if (e == ENETDOWN || e == ENODEV || e == ENXIO) {
        mark_down();
        return Status::kIoError;
      }
      return Status::kIoError;
    }
    const std::int64_t left = deadline - monotonic_ns();
    if (left <= 0) return Status::kNoData;
    pollfd p{};
    p.fd = fd_;
    p.events = POLLIN;
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(left / 1'000'000'000);
    ts.tv_nsec = static_cast<long>(left % 1'000'000'000);
    const int r = ppoll(&p, 1, &ts, nullptr);
    if (r < 0 && errno != EINTR) return Status::kIoError;
    if (r > 0 && (p.revents & (POLLERR | POLLHUP | POLLNVAL)) && !(p.revents & POLLIN)) {
      // A pending socket error (ENETDOWN after the interface went down) is reported by read().
      int err = 0;
      socklen_t len = sizeof err;
      getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len);
      if (err == ENETDOWN || err == ENODEV || err == ENXIO) {
        mark_down();
        return Status::kIoError;
      }
      if (err != 0) return Status::kIoError;
    }
  }
}

BusState SocketCan::state() {
  if (state_ == BusState::kDown) {
    try_recover();
  } else if (fd_ >= 0) {
    // Notice a down interface even when no call failed yet (cheap ioctl, no syscall storm:
    // state() is called at telemetry rate).
    if (!iface_up()) mark_down();
  }
  return state_;
}

}  // namespace mwd::hal::linux_hal
