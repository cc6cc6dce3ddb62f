#include "mwd/hal/linux/spidev.hpp"

#include <fcntl.h>
#include <linux/spi/spidev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace mwd::hal::linux_hal {

SpidevTransport::~SpidevTransport() { close(); }

void SpidevTransport::close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Status SpidevTransport::open(const SpidevConfig& cfg) {
  close();
  if (cfg.mode > 3 || cfg.speed_hz == 0 || cfg.bits_per_word == 0 || cfg.bits_per_word > 32) {
    error_ = "spidev: bad mode/speed/bits per word";
    return Status::kInvalid;
  }
  const int fd = ::open(cfg.path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0) {
    error_ = "spidev: cannot open " + cfg.path + ": " + std::strerror(errno);
    return Status::kIoError;
  }
  std::uint32_t mode = cfg.mode;
  if (cfg.no_cs) mode |= SPI_NO_CS;
  std::uint8_t mode8 = static_cast<std::uint8_t>(mode);
  std::uint32_t speed = cfg.speed_hz;
  std::uint8_t bits = cfg.bits_per_word;
  const char* what = nullptr;
  if (ioctl(fd, SPI_IOC_WR_MODE, &mode8) < 0) what = "SPI_IOC_WR_MODE";
  else if (ioctl(fd, SPI_IOC_WR_BITS_PER_WORD, &bits) < 0) what = "SPI_IOC_WR_BITS_PER_WORD";
  else if (ioctl(fd, SPI_IOC_WR_MAX_SPEED_HZ, &speed) < 0) what = "SPI_IOC_WR_MAX_SPEED_HZ";
  else if (ioctl(fd, SPI_IOC_RD_MODE, &mode8) < 0) what = "SPI_IOC_RD_MODE";
  else if (ioctl(fd, SPI_IOC_RD_MAX_SPEED_HZ, &speed) < 0) what = "SPI_IOC_RD_MAX_SPEED_HZ";
  if (what) {
    error_ = std::string("spidev: ") + what + " on " + cfg.path + ": " + std::strerror(errno);
    ::close(fd);
    return Status::kIoError;
  }
  if ((mode8 & 3u) != cfg.mode) {
    error_ = "spidev: " + cfg.path + " did not accept SPI mode " + std::to_string(cfg.mode);
    ::close(fd);
    return Status::kIoError;
  }
  fd_ = fd;
  speed_hz_ = speed;  // the controller may round down; keep what it reports
  bits_ = bits;
  error_.clear();
  return Status::kOk;
}

Status SpidevTransport::transfer(const std::uint8_t* tx, std::uint8_t* rx, std::size_t len) {
  if (fd_ < 0) return Status::kInvalid;
  if (len == 0 || len > 4096 || (!tx && !rx)) return Status::kInvalid;
  spi_ioc_transfer t{};
  t.tx_buf = reinterpret_cast<std::uintptr_t>(tx);
  t.rx_buf = reinterpret_cast<std::uintptr_t>(rx);
  t.len = static_cast<std::uint32_t>(len);
  t.speed_hz = speed_hz_;
  t.bits_per_word = bits_;
  t.cs_change = 0;
  int rc = 0;
  do {
    rc = ioctl(fd_, SPI_IOC_MESSAGE(1), &t);
  } while (rc < 0 && errno == EINTR);
  return rc < 0 ? Status::kIoError : Status::kOk;
}

}  // namespace mwd::hal::linux_hal
