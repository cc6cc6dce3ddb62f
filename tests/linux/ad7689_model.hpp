// A behavioural model of the AD7689 behind hal::SpiTransport, for tests (there is no SPI device
// on the build machines). It decodes every DIN word the way the chip does, keeps the chip's
// two-deep configuration pipeline, converts with a user function channel → code, and flags
// protocol errors instead of silently doing what the chip would do.
//
// Chip behaviour modelled, per transfer (= one CNV-low window, CNV = chip select):
//   SDO: the 16-bit result of the conversion started at the end of the previous transfer, MSB
//        first, then — if that conversion's CFG had RB = 0 — its 14-bit CFG, then zeros. Before
//        two conversions after power-up the result is 0 (undefined on the chip).
//   DIN: the first 14 bits are the CFG word; with bit 13 (overwrite) = 1 it becomes the pending
//        register, loaded at the end of the conversion this transfer's end starts; with bit 13 = 0
//        the register is kept.
//   End (CS↑): a conversion starts with the register loaded at the previous end of conversion.
// Power-up register 0x3FFF (sequencer scanning IN0..IN7, no readback), as the datasheet says.
// Protocol errors (recorded in errors(); with strict() also returned as kInvalid from transfer()):
//   kBadLength             not 2 or 4 bytes (the chip needs 16 SCKs for data, 30 with readback)
//   kCfgWithoutOverwrite   a non-zero DIN word with bit 13 clear: a write that the chip ignores
//   kReservedRef           REF = 100 or 101 written
//   kReadDuringConversion  a transfer within tCONV of the previous CNV↑ (needs a clock); the
//                          result is then garbage (all ones), as on the chip
// The model allocates (logs); it is a test double, not sampling-path code.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

#include "mwd/hal/clock.hpp"
#include "mwd/hal/spi.hpp"

namespace mwd::test {

struct Ad7689Cfg {
  std::uint16_t word = 0;  ///< the 14-bit value
  bool overwrite = false;
  std::uint8_t incc = 0, inx = 0, ref = 0, seq = 0;
  bool full_bw = false;
  bool readback = false;  ///< RB bit clear

  static Ad7689Cfg decode(std::uint16_t w14);
};

enum class Ad7689Error : std::uint8_t { kBadLength, kCfgWithoutOverwrite, kReservedRef, kReadDuringConversion };

struct Ad7689ModelTransfer {
  std::size_t len = 0;
  std::uint16_t din14 = 0;   ///< the first 14 DIN bits
  bool wrote = false;        ///< din14 had the overwrite bit and was taken
  std::uint16_t data = 0;    ///< result shifted out
  std::uint8_t converted = 0;  ///< channel of the conversion started at the end (8 = temperature)
  std::int64_t t_ns = 0;
};

class Ad7689Model final : public hal::SpiTransport {
 public:
  using CodeFn = std::function<std::uint16_t(std::uint8_t channel)>;
  static constexpr std::uint8_t kTempChannel = 8;

  explicit Ad7689Model(CodeFn fn, hal::Clock* clock = nullptr, std::int64_t tconv_ns = 2200)
      : fn_(std::move(fn)), clock_(clock), tconv_ns_(tconv_ns) {}

  hal::Status transfer(const std::uint8_t* tx, std::uint8_t* rx, std::size_t len) override;

  void set_strict(bool s) { strict_ = s; }
  /// The next n transfers fail with kIoError and do nothing (a broken bus).
  void fail_next(int n) { fail_next_ = n; }
  /// The next result's readback CFG has its INx bits flipped (a chip/bus fault).
  void corrupt_next_readback() { corrupt_readback_ = true; }
  void set_temperature_code(std::uint16_t c) { temp_code_ = c; }

  const std::vector<Ad7689Cfg>& cfg_writes() const { return writes_; }
  const std::vector<Ad7689ModelTransfer>& log() const { return log_; }
  const std::vector<Ad7689Error>& errors() const { return errors_; }
  std::uint16_t reg() const { return reg_; }
  std::size_t conversions() const { return conversions_; }

 private:
  struct Conversion {
    bool valid = false;
    std::uint16_t code = 0;
    std::uint16_t cfg = 0;  ///< the register it was converted with
  };
  std::uint8_t next_channel();

  CodeFn fn_;
  hal::Clock* clock_;
  std::int64_t tconv_ns_;
  bool strict_ = true;
  int fail_next_ = 0;
  bool corrupt_readback_ = false;
  std::uint16_t temp_code_ = 0x2000;
  std::uint16_t reg_ = 0x3FFF;      ///< in use by the acquisition now
  bool pending_valid_ = false;      ///< written, loaded at the end of the current conversion
  std::uint16_t pending_ = 0;
  std::uint8_t seq_pos_ = 0;        ///< sequencer position
  Conversion last_{};               ///< the conversion the next transfer reads
  std::int64_t last_cnv_ns_ = 0;
  bool converting_ = false;
  std::size_t conversions_ = 0;
  std::vector<Ad7689Cfg> writes_;
  std::vector<Ad7689ModelTransfer> log_;
  std::vector<Ad7689Error> errors_;
};

}  // namespace mwd::test
