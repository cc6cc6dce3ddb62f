// hal::SpiTransport over Linux spidev (/dev/spidevB.C): one SPI_IOC_MESSAGE(1) per transfer, so
// the kernel asserts chip select for exactly that transfer (cs_change = 0) and releases it after.
//
// Contract: open() (setup) configures mode (SPI_MODE_0..3, plus SPI_NO_CS when the device's frame
// signal is driven as a GPIO instead), speed and bits per word and reads them back; kInvalid for
// a bad argument, kIoError when the device cannot be opened or refuses a setting (the reason is
// in last_error()). transfer() is the sampling-path call: no heap, one ioctl, at most 4096 bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "mwd/hal/spi.hpp"

namespace mwd::hal::linux_hal {

struct SpidevConfig {
  std::string path = "/dev/spidev0.0";
  std::uint8_t mode = 0;  ///< SPI_MODE_0..3 (CPOL/CPHA); AD7689: mode 0 (data on SCK rising)
  bool no_cs = false;     ///< SPI_NO_CS: the driver frames the transfer itself (e.g. a CNV GPIO)
  std::uint32_t speed_hz = 10'000'000;
  std::uint8_t bits_per_word = 8;
};

class SpidevTransport final : public SpiTransport {
 public:
  SpidevTransport() = default;
  ~SpidevTransport() override;
  SpidevTransport(const SpidevTransport&) = delete;
  SpidevTransport& operator=(const SpidevTransport&) = delete;

  Status open(const SpidevConfig& cfg);
  void close();
  bool is_open() const { return fd_ >= 0; }
  Status transfer(const std::uint8_t* tx, std::uint8_t* rx, std::size_t len) override;
  const std::string& last_error() const { return error_; }

 private:
  int fd_ = -1;
  std::uint32_t speed_hz_ = 0;
  std::uint8_t bits_ = 8;
  std::string error_;
};

}  // namespace mwd::hal::linux_hal
