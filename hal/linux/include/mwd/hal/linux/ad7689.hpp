// AD7689 (16-bit, 8-channel, 250 kSPS PulSAR SAR ADC) as hal::Adc, over a hal::SpiTransport.
// Portable: it uses only HAL interfaces (SPI, Clock, optional CNV DigitalOut / EOC EdgeInput).
//
// The chip: a conversion starts on the CNV rising edge. With CNV wired to the SPI chip select (the
// default here, "CS mode, 4-wire, no busy indicator") every transfer is one CNV-low window: the
// chip shifts out, MSB first, the 16-bit result of the conversion started at the end of the
// previous transfer (then, if CFG.RB = 0, the 14-bit CFG that conversion used), while it shifts in
// a 14-bit CFG word on the first 14 SCK edges (bit 13 = "overwrite": 0 keeps the register, so an
// all-zero word is a no-op). CS/CNV going high at the end of the transfer starts the next
// conversion; the next transfer must wait tCONV.
//
// The pipeline (datasheet, "configuration register"; the vendor's no-OS driver says the same): a
// CFG written in transfer N is loaded at the end of the conversion started at the end of N, so
// it governs the conversion started at the end of N+1, whose result is read in transfer N+2.
// Reading result n therefore shows the configuration written two transfers (two CNV edges)
// before. Two dummy conversions are needed after power-up (the register powers up as 0x3FFF).
//
// Contract implemented here (that of hal::Adc):
//   select(a)   a = INx 0..7. If the register does not already hold CFG(a), one transfer writes
//               it (the result read is discarded). The internal mux switches at the end of the
//               conversion that transfer starts (≤ tCONV later), so the input settles during the
//               sampler's settling time, as for an external mux.
//   convert(c)  two transfers: the first discards the pending result and its end (CNV rising) is
//               the sampling instant of INx = the selected input; the second, tCONV later, reads
//               that result. So the returned code is always that of the currently selected input,
//               sampled during this call (≈ 1 transfer after entry), never a stale one, at the cost
//               of 2 transfers per conversion (+1 per channel change): 3 transfers and ~10 µs per
//               slot at 10 MHz SCK, against 1 ms slots.
//   With readback (default) every transfer checks that the CFG the chip reports for the result
//   equals the one the driver expects (bits 12..0): a mismatch is kCorrupt, an SPI failure
//   kIoError; either way the driver re-synchronises the pipeline (two writing transfers) on the
//   next call. No heap, no exceptions.
#pragma once

#include <array>
#include <cstdint>

#include "mwd/hal/adc.hpp"
#include "mwd/hal/clock.hpp"
#include "mwd/hal/gpio.hpp"
#include "mwd/hal/spi.hpp"

namespace mwd::hal::linux_hal {

namespace ad7689 {

// CFG[13:0] fields.
inline constexpr std::uint16_t kCfgOverwrite = 1u << 13;  ///< CFG: 1 = overwrite the register
inline constexpr unsigned kInccShift = 10;                ///< INCC[12:10] input configuration
inline constexpr unsigned kInxShift = 7;                  ///< INx[9:7] channel
inline constexpr unsigned kBwShift = 6;                   ///< BW: 1 = full bandwidth
inline constexpr unsigned kRefShift = 3;                  ///< REF[5:3] reference / buffer
inline constexpr unsigned kSeqShift = 1;                  ///< SEQ[2:1] sequencer
inline constexpr std::uint16_t kRbNoReadback = 1u << 0;   ///< RB: 0 = read back CFG after data
inline constexpr std::uint16_t kCfgMask = 0x3FFF;
inline constexpr std::uint16_t kPowerUpCfg = 0x3FFF;  ///< register value at power-up

enum class Incc : std::uint8_t {
  kBipolarDiff = 0,  ///< 00x: bipolar differential pairs, INx− at VREF/2
  kBipolarCom = 2,   ///< 010: bipolar, INx referenced to COM = VREF/2
  kTemperature = 3,  ///< 011: internal temperature sensor
  kUnipolarDiff = 4, ///< 10x: unipolar differential pairs, INx− at GND
  kUnipolarCom = 6,  ///< 110: unipolar, INx referenced to COM = GND ± 0.1 V
  kUnipolarGnd = 7,  ///< 111: unipolar, INx referenced to GND
};

enum class Ref : std::uint8_t {
  kInternal2V5 = 0,            ///< internal 2.5 V reference, buffered; temp sensor on
  kInternal4V096 = 1,          ///< internal 4.096 V reference, buffered; temp sensor on
  kExternalTemp = 2,           ///< external reference on REF, buffer off; temp sensor on
  kExternalTempBuffered = 3,   ///< external reference on REFIN, buffer on; temp sensor on
  kExternal = 6,               ///< external reference, internal ref/buffer/temp sensor off
  kExternalBuffered = 7,       ///< external reference on REFIN, buffer on; temp sensor off
};

enum class Seq : std::uint8_t { kDisabled = 0, kUpdateDuringSequence = 1, kScanThenTemp = 2, kScan = 3 };

inline constexpr std::uint8_t kChannels = 8;
inline constexpr std::int32_t kCodeMax = 65535;  ///< unipolar straight binary
// Timing (datasheet timing table; see the report on which supply range each applies to).
inline constexpr std::int64_t kTconvMax_ns = 2200;         ///< CNV↑ to data available, VDD 4.5–5.5 V
inline constexpr std::int64_t kTconvMaxLowVdd_ns = 3200;   ///< same, VDD below 4.5 V
inline constexpr std::int64_t kTacqMin_ns = 1800;          ///< acquisition time
inline constexpr std::int64_t kTcycMin_ns = 4000;          ///< CNV↑ to CNV↑ (250 kSPS)
inline constexpr std::uint32_t kThroughputMax_hz = 250'000;

/// The 14-bit CFG word (overwrite bit set).
constexpr std::uint16_t cfg_word(Incc incc, std::uint8_t inx, bool full_bw, Ref ref, Seq seq, bool readback) {
  return static_cast<std::uint16_t>(
      kCfgOverwrite | (static_cast<unsigned>(incc) & 7u) << kInccShift | (inx & 7u) << kInxShift |
      (full_bw ? 1u : 0u) << kBwShift | (static_cast<unsigned>(ref) & 7u) << kRefShift |
      (static_cast<unsigned>(seq) & 3u) << kSeqShift | (readback ? 0u : kRbNoReadback));
}

static_assert(cfg_word(Incc::kUnipolarGnd, 7, true, Ref::kExternalBuffered, Seq::kScan, false) == kPowerUpCfg);
static_assert(cfg_word(Incc::kUnipolarGnd, 5, true, Ref::kInternal4V096, Seq::kDisabled, true) == 0x3EC8);

}  // namespace ad7689

struct Ad7689Config {
  ad7689::Incc incc = ad7689::Incc::kUnipolarGnd;  ///< unipolar only (kUnipolarGnd / kUnipolarCom)
  ad7689::Ref ref = ad7689::Ref::kInternal4V096;
  bool full_bw = true;   ///< BW = 1; quarter bandwidth also needs ≤ 1/4 throughput
  bool readback = true;  ///< RB = 0: verify the CFG of every result (4-byte transfers)
  /// Wait from CNV↑ to the next transfer (no EOC line). Default: the conservative tCONV max; with
  /// a transfer of ≥ 0.8 µs (32 bits at ≤ 40 MHz) the CNV-to-CNV cycle stays ≥ tCYC = 4 µs.
  std::int64_t conversion_wait_ns = ad7689::kTconvMaxLowVdd_ns;
  std::int64_t eoc_timeout_ns = 1'000'000;  ///< with an EOC EdgeInput: no falling edge → kTimeout
};

class Ad7689 final : public Adc {
 public:
  /// cnv: optional CNV line driven as a GPIO (the SPI transport then runs without CS: low for the
  /// transfer, high starts the conversion). eoc: optional end-of-conversion line (falling edge
  /// = data ready), waited for instead of conversion_wait_ns.
  Ad7689(SpiTransport& spi, Clock& clock, const Ad7689Config& cfg = {}, DigitalOut* cnv = nullptr,
         EdgeInput* eoc = nullptr)
      : spi_(spi), clock_(clock), cfg_(cfg), cnv_(cnv), eoc_(eoc) {}

  /// Setup: checks the configuration (kInvalid for a bipolar/temperature INCC or a reserved REF),
  /// then the two power-up dummy conversions, writing CFG(IN0).
  Status init();
  Status select(std::uint8_t mux_address) override;
  Status convert(std::int32_t& code) override;
  std::int32_t code_max() const override { return ad7689::kCodeMax; }

  /// The CFG word this driver writes for input inx.
  std::uint16_t cfg_for(std::uint8_t inx) const {
    return ad7689::cfg_word(cfg_.incc, inx, cfg_.full_bw, cfg_.ref, ad7689::Seq::kDisabled, cfg_.readback);
  }
  std::uint8_t selected() const { return selected_; }
  std::uint64_t transfers() const { return transfers_; }
  std::uint64_t readback_errors() const { return readback_errors_; }
  std::uint64_t resyncs() const { return resyncs_; }
  /// The CNV↑ instant of the conversion the last convert() returned (≈ the end of its first transfer).
  std::int64_t last_sample_ns() const { return last_sample_ns_; }

 private:
  /// One CNV-low window: write `cfg` (or keep the register), read the pending result.
  Status cycle(bool write, std::uint16_t cfg, std::uint16_t& data);
  Status resync(std::uint8_t inx);
  Status wait_conversion();

  SpiTransport& spi_;
  Clock& clock_;
  Ad7689Config cfg_;
  DigitalOut* cnv_;
  EdgeInput* eoc_;
  std::array<std::uint8_t, 4> tx_{};
  std::array<std::uint8_t, 4> rx_{};
  // What the chip holds, as far as the driver knows:
  std::uint16_t reg_ = ad7689::kPowerUpCfg;  ///< CFG the next conversion will use
  std::uint16_t in_flight_ = 0;              ///< CFG of the conversion the next transfer reads
  bool reg_known_ = false;
  bool in_flight_known_ = false;
  bool conversion_pending_ = false;  ///< a conversion was started and not yet waited for
  bool initialized_ = false;
  bool synced_ = false;
  std::uint8_t selected_ = 0;
  std::int64_t last_cnv_ns_ = 0;
  std::int64_t last_sample_ns_ = 0;
  std::uint64_t transfers_ = 0;
  std::uint64_t readback_errors_ = 0;
  std::uint64_t resyncs_ = 0;
};

}  // namespace mwd::hal::linux_hal
