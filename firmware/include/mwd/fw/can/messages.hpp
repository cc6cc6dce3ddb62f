// The probe's CAN protocol as one constexpr table: messages, signals, scaling, value tables.
//
// This table is the single source of truth: the probe's packers, the surface decoder
// (mwd-decode) and firmware/can/mwd_probe.dbc all follow it, and a test parses the DBC and checks
// every signal against it. Layouts, rates and rules: docs/can-protocol.md.
//
// Identifiers: 29-bit, id = kIdBase | function << 4 | node, node 0..15, so up to 16 probes share
// a bus; a lower function code wins arbitration. Every message is 8 bytes: byte 0 the E2E CRC-8,
// bits 8..11 the rolling counter (frame.hpp), the rest signals (Intel byte order).
//
// Physical value = raw · factor + offset. Packing clamps to [min, max] and rounds to the nearest
// raw step; a non-finite value packs as `min` (the frame's flags say why it is not valid).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iterator>
#include <string_view>
#include <type_traits>

#include "mwd/fw/can/frame.hpp"

namespace mwd::fw::can {

inline constexpr std::uint32_t kIdBase = 0x18D00000u;
inline constexpr std::uint32_t kIdBaseMask = 0x1FFFF000u;
inline constexpr std::uint8_t kMaxNode = 15;

enum class Msg : std::uint8_t {
  kCommand = 0,
  kCommandAck,
  kFastToolface,
  kStreamAngles,
  kStreamField,
  kStreamQc,
  kHealth,
  kHealthCounters,
  kRawG,
  kRawM,
  kRawAux,
  kSurveyRecAngles,
  kSurveyRecToolface,
  kSurveyRecField,
  kSurveyRecSpread,
  kSurveyRecTime,
  kSurveyRecQc,
  kDynamics,
  kDynamicsVib,
};
inline constexpr std::size_t kNumMsgs = 19;

/// A text of the table: a signal's or message's name, a unit, a comment, a value's text. The host
/// (DBC writer, decoder, tests) reads them. An MCU image packs by index and never does, so with
/// MWD_CAN_NO_TEXT (the MCU boards' cmake) a text is an empty object: the literal is taken and
/// dropped at compile time, and neither its characters nor a pointer to them are in the image.
/// Reading a text there does not compile (no conversion), nor does looking a signal up by name
/// (signal_index) or the command processor that does (command.hpp).
#if defined(MWD_CAN_NO_TEXT)
struct Text {
  constexpr Text(const char*) {}  // NOLINT(google-explicit-constructor): the table's literals
};
#else
using Text = const char*;
#endif

enum class Ecu : std::uint8_t { kProbe, kSurface };
inline constexpr Text kEcuNames[] = {"MWD_PROBE", "SURFACE"};

struct ValueDesc {
  std::int32_t value;
  Text text;
};

inline constexpr std::int16_t kNoMux = -1;  ///< signal always present
inline constexpr std::int16_t kMuxer = -2;  ///< the multiplexer switch itself

struct SignalDef {
  Text name;
  std::uint8_t start, len;
  bool is_signed;
  double factor, offset, min, max;
  Text unit;
  std::int16_t mux;  ///< kNoMux, kMuxer, or the multiplexer value this signal belongs to
  const ValueDesc* values;
  std::uint8_t nvalues;
  Text comment;
};

struct MessageDef {
  Msg msg;
  Text name;
  std::uint8_t function;  ///< bits 4..11 of the id
  std::uint8_t dlc;
  Ecu tx;
  std::uint32_t period_ms;  ///< default cycle time; 0 = on event / on request
  const SignalDef* sig;
  std::uint8_t nsig;
  Text comment;
};

// ---- value tables ------------------------------------------------------------------------------
inline constexpr ValueDesc kVtTfType[] = {{0, "GTF"}, {1, "MTF"}};
inline constexpr ValueDesc kVtBool[] = {{0, "NO"}, {1, "YES"}};
inline constexpr ValueDesc kVtFlag[] = {{0, "CLEAR"}, {1, "RAISED"}};
inline constexpr ValueDesc kVtMotionState[] = {{0, "STATIC"}, {1, "SLIDING"}, {2, "ROTATING"}};
inline constexpr ValueDesc kVtFlow[] = {{0, "OFF"}, {1, "ON"}, {3, "NO_INPUT"}};
inline constexpr ValueDesc kVtProbeState[] = {{0, "IDLE"}, {1, "SAMPLING"}, {2, "FAULT"}};
inline constexpr ValueDesc kVtMode[] = {{0, "IDLE"}, {1, "SAMPLING"}};
inline constexpr ValueDesc kVtMethod[] = {{0, "NONE"}, {1, "SEED"}, {2, "RESAMPLE"}, {3, "AUTO"}};
inline constexpr ValueDesc kVtPollVariant[] = {{1, "V1_GX_GY_GZ_MX_MY_MZ_VSUP_TEMP"},
                                               {2, "V2_GX_GY_MX_MY_GZ_MZ_VSUP_TEMP"},
                                               {3, "V3_GX_MX_GY_MY_GZ_MZ_VSUP_TEMP"},
                                               {4, "V4_GX_MX_GY_MY_GZ_MZ"}};

enum class CommandCode : std::uint8_t {
  kNone = 0,
  kSetPollSequence = 1,
  kSetMethod = 2,
  kSetReferenceField = 3,
  kSetReferenceGravity = 4,
  kSetRates = 5,
  kRequestSurvey = 6,
  kSetRawDiag = 7,
  kSetMode = 8,
};
inline constexpr ValueDesc kVtCommand[] = {{0, "NONE"},
                                           {1, "SET_POLL_SEQUENCE"},
                                           {2, "SET_METHOD"},
                                           {3, "SET_REFERENCE_FIELD"},
                                           {4, "SET_REFERENCE_GRAVITY"},
                                           {5, "SET_RATES"},
                                           {6, "REQUEST_SURVEY"},
                                           {7, "SET_RAW_DIAG"},
                                           {8, "SET_MODE"}};

enum class AckResult : std::uint8_t {
  kAccepted = 0,
  kUnknownCommand = 1,
  kOutOfRange = 2,
  kUnsafeState = 3,
  kBadCrc = 4,
  kBadLength = 5,
  kBusLoad = 6,
  kRepeated = 7,
};
inline constexpr ValueDesc kVtAckResult[] = {{0, "ACCEPTED"},     {1, "UNKNOWN_COMMAND"}, {2, "OUT_OF_RANGE"},
                                             {3, "UNSAFE_STATE"}, {4, "BAD_CRC"},         {5, "BAD_LENGTH"},
                                             {6, "BUS_LOAD"},     {7, "REPEATED"}};

#define MWD_VT(t) t, static_cast<std::uint8_t>(std::size(t))
// clang-format off
inline constexpr SignalDef kSigE2eCrc = {
    "E2E_CRC", 0, 8, false, 1, 0, 0, 255, "", kNoMux, nullptr, 0,
    "CRC-8/SAE-J1850 (poly 0x1D, init 0xFF, xorout 0xFF, AUTOSAR E2E profile 1) over the data id (low "
    "16 bits of the CAN id, low byte first) and data bytes 1..7"};
inline constexpr SignalDef kSigE2eCounter = {
    "E2E_Counter", 8, 4, false, 1, 0, 0, 15, "", kNoMux, nullptr, 0,
    "Rolling counter, +1 per transmission of this message by this node, wraps 15 -> 0"};
// clang-format on
#define MWD_E2E kSigE2eCrc, kSigE2eCounter

// ---- signals -----------------------------------------------------------------------------------
inline constexpr SignalDef kSigCommand[] = {
    MWD_E2E,
    {"CommandCode", 16, 8, false, 1, 0, 0, 255, "", kMuxer, MWD_VT(kVtCommand),
     "Command; selects the parameters"},
    {"PollVariant", 24, 8, false, 1, 0, 1, 4, "", 1, MWD_VT(kVtPollVariant),
     "Poll sequence: Table 1 variant"},
    {"Method", 24, 8, false, 1, 0, 0, 3, "", 2, MWD_VT(kVtMethod), "Dynamic-error correction method"},
    {"RefBTotal", 24, 16, false, 2, 0, 1000, 100000, "nT", 3, nullptr, 0, "Reference B-total"},
    {"RefDip", 40, 16, true, 0.01, 0, -90, 90, "deg", 3, nullptr, 0, "Reference dip, + below horizontal"},
    {"RefGTotal", 24, 16, false, 0.0001, 0, 0.5, 1.5, "g", 4, nullptr, 0, "Reference G-total"},
    {"FastTfPeriod", 24, 16, false, 1, 0, 0, 10000, "ms", 5, nullptr, 0,
     "Fast toolface period, 0 = off, else >= 2"},
    {"StreamPeriod", 40, 16, false, 1, 0, 0, 60000, "ms", 5, nullptr, 0,
     "Stream period, 0 = off, else >= 20"},
    {"HealthPeriod", 56, 8, false, 1, 0, 1, 255, "s", 5, nullptr, 0, "Health period"},
    {"SurveyNumber", 24, 16, false, 1, 0, 0, 65535, "", 6, nullptr, 0,
     "Survey record to resend, 0 = the latest; one not kept: OUT_OF_RANGE"},
    {"RawDiagPeriod", 24, 16, false, 1, 0, 0, 10000, "ms", 7, nullptr, 0,
     "Raw diagnostics period, 0 = off, else >= 20"},
    {"ProbeMode", 24, 8, false, 1, 0, 0, 1, "", 8, MWD_VT(kVtMode), "Requested probe mode"},
};

inline constexpr SignalDef kSigCommandAck[] = {
    MWD_E2E,
    {"AckCommandCode", 16, 8, false, 1, 0, 0, 255, "", kNoMux, MWD_VT(kVtCommand),
     "Command being acknowledged"},
    {"AckResult", 24, 8, false, 1, 0, 0, 255, "", kNoMux, MWD_VT(kVtAckResult),
     "0 = accepted and applied, else why not"},
    {"AckCommandCounter", 32, 4, false, 1, 0, 0, 15, "", kNoMux, nullptr, 0,
     "E2E counter of the command being acknowledged"},
    {"AckDetail", 40, 8, false, 1, 0, 0, 255, "", kNoMux, nullptr, 0,
     "For OUT_OF_RANGE: 1-based parameter at fault; else 0"},
    {"AckProbeState", 48, 2, false, 1, 0, 0, 3, "", kNoMux, MWD_VT(kVtProbeState),
     "Probe state after the command"},
};

inline constexpr SignalDef kSigFastToolface[] = {
    MWD_E2E,
    {"TF_Type", 12, 1, false, 1, 0, 0, 1, "", kNoMux, MWD_VT(kVtTfType),
     "Toolface reference: gravity or magnetic"},
    {"TF_Valid", 13, 1, false, 1, 0, 0, 1, "", kNoMux, MWD_VT(kVtBool), "0: toolface undefined or input bad"},
    {"Toolface", 16, 16, false, 0.01, 0, 0, 359.99, "deg", kNoMux, nullptr, 0,
     "Toolface of the latest frame"},
    {"Inclination", 32, 16, false, 0.01, 0, 0, 180, "deg", kNoMux, nullptr, 0,
     "Inclination of the latest frame"},
    {"FrameSeq", 48, 16, false, 1, 0, 0, 65535, "", kNoMux, nullptr, 0, "Low 16 bits of the frame number"},
};

inline constexpr SignalDef kSigStreamAngles[] = {
    MWD_E2E,
    {"TF_Type", 12, 1, false, 1, 0, 0, 1, "", kNoMux, MWD_VT(kVtTfType),
     "Toolface reference: gravity or magnetic"},
    {"Inclination", 16, 16, false, 0.01, 0, 0, 180, "deg", kNoMux, nullptr, 0, "Inclination"},
    {"Azimuth", 32, 16, false, 0.01, 0, 0, 359.99, "deg", kNoMux, nullptr, 0, "Magnetic azimuth"},
    {"Toolface", 48, 16, false, 0.01, 0, 0, 359.99, "deg", kNoMux, nullptr, 0, "Toolface (type in TF_Type)"},
};

inline constexpr SignalDef kSigStreamField[] = {
    MWD_E2E,
    {"GTotal", 16, 16, false, 0.0001, 0, 0, 6.5535, "g", kNoMux, nullptr, 0, "Measured G-total"},
    {"BTotal", 32, 16, false, 2, 0, 0, 131070, "nT", kNoMux, nullptr, 0, "Measured B-total"},
    {"Dip", 48, 16, true, 0.01, 0, -90, 90, "deg", kNoMux, nullptr, 0,
     "Measured magnetic dip, + below horizontal"},
};

#define MWD_QC(name, bit, what) \
  { name, bit, 1, false, 1, 0, 0, 1, "", kNoMux, MWD_VT(kVtFlag), what }
inline constexpr SignalDef kSigStreamQc[] = {
    MWD_E2E,
    {"StreamCount", 12, 16, false, 1, 0, 0, 65535, "", kNoMux, nullptr, 0,
     "Stream transmissions since boot, wraps"},
    {"Temperature", 28, 12, false, 0.1, -50, -50, 300, "degC", kNoMux, nullptr, 0, "Sensor temperature"},
    MWD_QC("QC_G_TOTAL", 40, "G-total outside reference +- tolerance"),
    MWD_QC("QC_B_TOTAL", 41, "B-total outside reference +- tolerance"),
    MWD_QC("QC_DIP", 42, "Dip outside reference +- tolerance"),
    MWD_QC("QC_G_INVALID", 43, "Accelerometer vector invalid"),
    MWD_QC("QC_M_INVALID", 44, "Magnetometer vector invalid"),
    MWD_QC("QC_TF_UNDEFINED", 45, "Toolface undefined (vertical)"),
    MWD_QC("QC_AZI_UNDEFINED", 46, "Azimuth undefined"),
    MWD_QC("QC_CORRECTION", 47, "Dynamic correction not applied"),
    MWD_QC("QC_WARMUP", 48, "Estimator still converging"),
    MWD_QC("QC_STABILITY", 49, "Survey records only: the tool moved while averaging (never raised on a frame)"),
    MWD_QC("QC_SATURATED", 52, "A channel at the ADC rails"),
    MWD_QC("QC_MISSING", 53, "A channel of the poll sequence missing"),
    MWD_QC("QC_LATE", 54, "A conversion came late"),
    MWD_QC("QC_STUCK", 55, "A channel stuck"),
    MWD_QC("QC_SPIKE", 56, "A component outside the physical envelope"),
    MWD_QC("QC_BROWNOUT", 57, "Supply below its minimum"),
    MWD_QC("QC_TEMP_RANGE", 58, "Temperature outside the calibrated range"),
    MWD_QC("QC_UNCALIBRATED", 59, "Running on identity calibration"),
    MWD_QC("QC_BAD_INPUT", 60, "Malformed input"),
    MWD_QC("QC_TIME_ORDER", 61, "Timestamps out of order"),
    MWD_QC("QC_OVERRUN", 62, "Frames lost before this one"),
};
#undef MWD_QC

inline constexpr SignalDef kSigHealth[] = {
    MWD_E2E,
    {"ProbeState", 12, 2, false, 1, 0, 0, 3, "", kNoMux, MWD_VT(kVtProbeState),
     "IDLE = safe state (configurable)"},
    {"Calibrated", 14, 1, false, 1, 0, 0, 1, "", kNoMux, MWD_VT(kVtBool),
     "0: running on identity calibration"},
    {"Supply", 16, 12, false, 0.01, 0, 0, 40.95, "V", kNoMux, nullptr, 0, "Supply voltage"},
    {"Temperature", 28, 12, false, 0.1, -50, -50, 300, "degC", kNoMux, nullptr, 0, "Sensor temperature"},
    {"ResetCount", 40, 8, false, 1, 0, 0, 255, "", kNoMux, nullptr, 0,
     "Resets since the counters were cleared, saturating"},
    {"RxCrcErrors", 48, 16, false, 1, 0, 0, 65535, "", kNoMux, nullptr, 0,
     "Received commands with a bad CRC, saturating"},
};

inline constexpr SignalDef kSigHealthCounters[] = {
    MWD_E2E,
    {"Overruns", 16, 16, false, 1, 0, 0, 65535, "", kNoMux, nullptr, 0,
     "Frames lost to a full frame ring, saturating"},
    {"DroppedConversions", 32, 16, false, 1, 0, 0, 65535, "", kNoMux, nullptr, 0,
     "Failed ADC conversions, saturating"},
    {"TxDropped", 48, 16, false, 1, 0, 0, 65535, "", kNoMux, nullptr, 0,
     "CAN frames dropped by the full transmit queue, saturating"},
};

#define MWD_RAW(name, start, what) \
  { name, start, 16, false, 1, 0, 0, 65535, "", kNoMux, nullptr, 0, what }
inline constexpr SignalDef kSigRawG[] = {MWD_E2E, MWD_RAW("RawGx", 16, "ADC code of gx"),
                                         MWD_RAW("RawGy", 32, "ADC code of gy"),
                                         MWD_RAW("RawGz", 48, "ADC code of gz")};
inline constexpr SignalDef kSigRawM[] = {MWD_E2E, MWD_RAW("RawMx", 16, "ADC code of mx"),
                                         MWD_RAW("RawMy", 32, "ADC code of my"),
                                         MWD_RAW("RawMz", 48, "ADC code of mz")};
inline constexpr SignalDef kSigRawAux[] = {MWD_E2E, MWD_RAW("RawVsup", 16, "ADC code of the supply channel"),
                                           MWD_RAW("RawTemp", 32, "ADC code of the temperature channel"),
                                           MWD_RAW("RawFrameSeq", 48, "Low 16 bits of the frame number")};
#undef MWD_RAW

// ---- survey records (taken when the string is at rest; fw/directional.hpp) ----------------------
// Six messages per survey, each with its number; MWD_SurveyRecQc goes last and closes the record.
#define MWD_SURVEY_NO                                                                      \
  {"SurveyNumber", 12, 16, false, 1, 0, 1, 65535, "", kNoMux, nullptr, 0,                  \
   "Survey record number since boot, from 1 (0 is never a number)"}
inline constexpr SignalDef kSigSurveyRecAngles[] = {
    MWD_E2E, MWD_SURVEY_NO,
    {"Inclination", 28, 18, false, 0.001, 0, 0, 180, "deg", kNoMux, nullptr, 0,
     "Survey inclination, from the averaged vectors"},
    {"Azimuth", 46, 18, false, 0.002, 0, 0, 359.998, "deg", kNoMux, nullptr, 0,
     "Survey magnetic azimuth, from the averaged vectors"},
};
inline constexpr SignalDef kSigSurveyRecToolface[] = {
    MWD_E2E, MWD_SURVEY_NO,
    {"Toolface", 28, 18, false, 0.002, 0, 0, 359.998, "deg", kNoMux, nullptr, 0,
     "Survey toolface (type in TF_Type)"},
    {"TF_Type", 46, 1, false, 1, 0, 0, 1, "", kNoMux, MWD_VT(kVtTfType),
     "Toolface reference: gravity or magnetic (the frames' MTF rule)"},
    {"Temperature", 47, 12, false, 0.1, -50, -50, 300, "degC", kNoMux, nullptr, 0,
     "Mean sensor temperature over the averaged frames"},
};
inline constexpr SignalDef kSigSurveyRecField[] = {
    MWD_E2E, MWD_SURVEY_NO,
    {"GTotal", 28, 16, false, 0.0001, 0, 0, 6.5535, "g", kNoMux, nullptr, 0, "Survey G-total"},
    {"BTotal", 44, 20, false, 0.1, 0, 0, 104857.5, "nT", kNoMux, nullptr, 0, "Survey B-total"},
};
inline constexpr SignalDef kSigSurveyRecSpread[] = {
    MWD_E2E, MWD_SURVEY_NO,
    {"Dip", 28, 16, true, 0.01, 0, -90, 90, "deg", kNoMux, nullptr, 0, "Survey magnetic dip, + below horizontal"},
    {"IncSd", 44, 10, false, 0.001, 0, 0, 1.023, "deg", kNoMux, nullptr, 0,
     "Standard deviation of the inclination over the averaged frames, saturating"},
    {"TfSd", 54, 10, false, 0.005, 0, 0, 5.115, "deg", kNoMux, nullptr, 0,
     "Standard deviation of the toolface over the averaged frames, saturating"},
};
inline constexpr SignalDef kSigSurveyRecTime[] = {
    MWD_E2E, MWD_SURVEY_NO,
    {"TEnd", 28, 28, false, 0.01, 0, 0, 2684354.55, "s", kNoMux, nullptr, 0,
     "Instant (gx conversion) of the last averaged frame, on the probe's clock, saturating"},
    {"Span", 56, 8, false, 0.1, 0, 0, 25.5, "s", kNoMux, nullptr, 0,
     "TEnd minus the instant of the first averaged frame"},
};
#define MWD_SQC(name, bit, what) \
  { name, bit, 1, false, 1, 0, 0, 1, "", kNoMux, MWD_VT(kVtFlag), what }
inline constexpr SignalDef kSigSurveyRecQc[] = {
    MWD_E2E, MWD_SURVEY_NO,
    {"AziSd", 28, 10, false, 0.005, 0, 0, 5.115, "deg", kNoMux, nullptr, 0,
     "Standard deviation of the azimuth over the averaged frames, saturating"},
    {"Frames", 38, 14, false, 1, 0, 0, 16383, "", kNoMux, nullptr, 0, "Frames averaged, saturating"},
    MWD_SQC("SQC_G_TOTAL", 52, "G-total outside reference +- tolerance"),
    MWD_SQC("SQC_B_TOTAL", 53, "B-total outside reference +- tolerance"),
    MWD_SQC("SQC_DIP", 54, "Dip outside reference +- tolerance"),
    MWD_SQC("SQC_G_INVALID", 55, "Accelerometer vector invalid"),
    MWD_SQC("SQC_M_INVALID", 56, "Magnetometer vector invalid"),
    MWD_SQC("SQC_TF_UNDEFINED", 57, "Toolface undefined (vertical)"),
    MWD_SQC("SQC_AZI_UNDEFINED", 58, "Azimuth undefined"),
    MWD_SQC("SQC_STABILITY", 59, "The averaged vectors' spread shows that the tool moved"),
    MWD_SQC("SQC_TEMP_RANGE", 60, "Temperature outside the calibrated range"),
    MWD_SQC("SQC_UNCALIBRATED", 61, "Running on identity calibration"),
};
#undef MWD_SQC
#undef MWD_SURVEY_NO

// ---- drilling dynamics (one pair per dynamics period; fw/directional.hpp) -----------------------
inline constexpr SignalDef kSigDynamics[] = {
    MWD_E2E,
    {"MotionState", 12, 2, false, 1, 0, 0, 2, "", kNoMux, MWD_VT(kVtMotionState),
     "Motion state at the end of the period"},
    {"Flow", 14, 2, false, 1, 0, 0, 3, "", kNoMux, MWD_VT(kVtFlow), "Flow input at the end of the period"},
    {"Rpm", 16, 16, true, 0.1, 0, -3000, 3000, "rpm", kNoMux, nullptr, 0,
     "Mean rotation rate over the period, + when the toolface increases"},
    {"RpmMin", 32, 16, true, 0.1, 0, -3000, 3000, "rpm", kNoMux, nullptr, 0,
     "Lowest per-frame rotation rate over the stick-slip window"},
    {"RpmMax", 48, 16, true, 0.1, 0, -3000, 3000, "rpm", kNoMux, nullptr, 0,
     "Highest per-frame rotation rate over the stick-slip window"},
};
inline constexpr SignalDef kSigDynamicsVib[] = {
    MWD_E2E,
    {"StickSlip", 12, 12, false, 0.01, 0, 0, 40.95, "", kNoMux, nullptr, 0,
     "(RpmMax - RpmMin) / (2 |mean rpm over the window|), 0 when not rotating"},
    {"LatVib", 24, 14, false, 0.0005, 0, 0, 8.1915, "g", kNoMux, nullptr, 0,
     "RMS lateral acceleration residual over the period"},
    {"AxVib", 38, 14, false, 0.0005, 0, 0, 8.1915, "g", kNoMux, nullptr, 0,
     "RMS axial acceleration residual over the period"},
    {"Shocks", 52, 12, false, 1, 0, 0, 4095, "", kNoMux, nullptr, 0,
     "Shock events (saturated accelerometer runs) in the period, saturating"},
};

#define MWD_SIGS(s) s, static_cast<std::uint8_t>(std::size(s))
// The command messages' signals (the surface's MWD_Command, the probe's MWD_CommandAck): an image
// that takes no commands (MWD_CAN_NO_COMMANDS, the MCU boards' cmake) needs neither, and keeps both
// messages without them (ids, lookup and the transmit priorities unchanged; command.hpp's
// processor and make_command are not built there).
#if defined(MWD_CAN_NO_COMMANDS)
#define MWD_CMD_SIGS(s) nullptr, 0
#else
#define MWD_CMD_SIGS(s) MWD_SIGS(s)
#endif
inline constexpr MessageDef kMessages[kNumMsgs] = {
    {Msg::kCommand, "MWD_Command", 0x01, 8, Ecu::kSurface, 0, MWD_CMD_SIGS(kSigCommand),
     "Configuration command from the surface; applied only when valid (and, for configuration, in IDLE)"},
    {Msg::kCommandAck, "MWD_CommandAck", 0x02, 8, Ecu::kProbe, 0, MWD_CMD_SIGS(kSigCommandAck),
     "Acknowledgement of every command received, positive or negative"},
    {Msg::kFastToolface, "MWD_FastToolface", 0x03, 8, Ecu::kProbe, 10, MWD_SIGS(kSigFastToolface),
     "Toolface for steering while sliding"},
    {Msg::kStreamAngles, "MWD_StreamAngles", 0x04, 8, Ecu::kProbe, 100, MWD_SIGS(kSigStreamAngles),
     "Continuous stream 1/3: the latest frame's angles (not a survey record)"},
    {Msg::kStreamField, "MWD_StreamField", 0x05, 8, Ecu::kProbe, 100, MWD_SIGS(kSigStreamField),
     "Continuous stream 2/3: the latest frame's field magnitudes (QC figures)"},
    {Msg::kStreamQc, "MWD_StreamQc", 0x06, 8, Ecu::kProbe, 100, MWD_SIGS(kSigStreamQc),
     "Continuous stream 3/3: transmission count, temperature, the latest frame's QC flags"},
    {Msg::kHealth, "MWD_Health", 0x08, 8, Ecu::kProbe, 1000, MWD_SIGS(kSigHealth), "Probe health"},
    {Msg::kHealthCounters, "MWD_HealthCounters", 0x09, 8, Ecu::kProbe, 1000, MWD_SIGS(kSigHealthCounters),
     "Error counters"},
    {Msg::kRawG, "MWD_RawG", 0x0A, 8, Ecu::kProbe, 0, MWD_SIGS(kSigRawG),
     "Raw accelerometer codes (on request)"},
    {Msg::kRawM, "MWD_RawM", 0x0B, 8, Ecu::kProbe, 0, MWD_SIGS(kSigRawM), "Raw fluxgate codes (on request)"},
    {Msg::kRawAux, "MWD_RawAux", 0x0C, 8, Ecu::kProbe, 0, MWD_SIGS(kSigRawAux),
     "Raw auxiliary codes (on request)"},
    {Msg::kSurveyRecAngles, "MWD_SurveyRecAngles", 0x10, 8, Ecu::kProbe, 0, MWD_SIGS(kSigSurveyRecAngles),
     "Survey record 1/6: inclination, azimuth (when taken and on REQUEST_SURVEY)"},
    {Msg::kSurveyRecToolface, "MWD_SurveyRecToolface", 0x11, 8, Ecu::kProbe, 0, MWD_SIGS(kSigSurveyRecToolface),
     "Survey record 2/6: toolface, temperature"},
    {Msg::kSurveyRecField, "MWD_SurveyRecField", 0x12, 8, Ecu::kProbe, 0, MWD_SIGS(kSigSurveyRecField),
     "Survey record 3/6: G-total, B-total"},
    {Msg::kSurveyRecSpread, "MWD_SurveyRecSpread", 0x13, 8, Ecu::kProbe, 0, MWD_SIGS(kSigSurveyRecSpread),
     "Survey record 4/6: dip, spread of inclination and toolface"},
    {Msg::kSurveyRecTime, "MWD_SurveyRecTime", 0x14, 8, Ecu::kProbe, 0, MWD_SIGS(kSigSurveyRecTime),
     "Survey record 5/6: the averaged span"},
    {Msg::kSurveyRecQc, "MWD_SurveyRecQc", 0x15, 8, Ecu::kProbe, 0, MWD_SIGS(kSigSurveyRecQc),
     "Survey record 6/6: spread of azimuth, frames, QC flags; closes the record"},
    {Msg::kDynamics, "MWD_Dynamics", 0x18, 8, Ecu::kProbe, 1000, MWD_SIGS(kSigDynamics),
     "Drilling dynamics 1/2: motion state, flow, rotation rate and its extremes"},
    {Msg::kDynamicsVib, "MWD_DynamicsVib", 0x19, 8, Ecu::kProbe, 1000, MWD_SIGS(kSigDynamicsVib),
     "Drilling dynamics 2/2: stick-slip index, vibration, shocks; closes the period"},
};
#undef MWD_CMD_SIGS
#undef MWD_SIGS
#undef MWD_VT
#undef MWD_E2E

constexpr const MessageDef& def(Msg m) {
  return kMessages[static_cast<std::size_t>(m)];
}

constexpr std::uint32_t make_id(Msg m, std::uint8_t node) {
  return kIdBase | (static_cast<std::uint32_t>(def(m).function) << 4) | (node & 0x0Fu);
}

/// The message and node of a 29-bit id, or nullptr if the id is not ours.
constexpr const MessageDef* lookup(std::uint32_t id, bool extended, std::uint8_t& node) {
  if (!extended || (id & kIdBaseMask) != kIdBase) return nullptr;
  const auto fn = static_cast<std::uint8_t>((id >> 4) & 0xFFu);
  for (const MessageDef& m : kMessages) {
    if (m.function == fn) {
      node = static_cast<std::uint8_t>(id & 0x0Fu);
      return &m;
    }
  }
  return nullptr;
}

#if !defined(MWD_CAN_NO_TEXT)
/// Index of a signal by name within a message, or -1.
constexpr int signal_index(const MessageDef& m, std::string_view name) {
  for (std::uint8_t i = 0; i < m.nsig; ++i)
    if (name == m.sig[i].name) return i;
  return -1;
}
#endif

// ---- physical ↔ raw ----------------------------------------------------------------------------
/// Raw bits (masked to the signal's length) for a physical value: clamped to [min, max], rounded.
inline std::uint64_t to_raw(const SignalDef& s, double phys) {
  double v = phys;
  if (!(v == v) || v - v != 0.0) v = s.min;  // NaN or ±inf
  if (v < s.min) v = s.min;
  if (v > s.max) v = s.max;
  const auto r = static_cast<std::int64_t>(std::llround((v - s.offset) / s.factor));
  return static_cast<std::uint64_t>(r) & low_mask(s.len);
}

inline double from_raw(const SignalDef& s, std::uint64_t raw) {
  const double r = s.is_signed ? static_cast<double>(sign_extend(raw, s.len)) : static_cast<double>(raw);
  return r * s.factor + s.offset;
}

/// Whether a signal is present in a frame whose multiplexer reads `mux_value` (-1: no muxer).
constexpr bool signal_active(const SignalDef& s, std::int32_t mux_value) {
  return s.mux < 0 || s.mux == mux_value;
}

/// The multiplexer value of a frame of message `m`, or -1 if the message is not multiplexed.
constexpr std::int32_t mux_value(const MessageDef& m, const Frame& f) {
  for (std::uint8_t i = 0; i < m.nsig; ++i)
    if (m.sig[i].mux == kMuxer) return static_cast<std::int32_t>(get_bits(f, m.sig[i].start, m.sig[i].len));
  return -1;
}

/// Packs a frame: `phys[i]` is the physical value of signal i of the message (the E2E CRC and
/// counter entries, 0 and 1, are ignored; pass 0). Signals not active for the frame's
/// multiplexer value are skipped. `n` must be def(m).nsig.
inline Frame pack(Msg m, std::uint8_t node, std::uint8_t counter, const double* phys, std::size_t n) {
  const MessageDef& d = def(m);
  Frame f;
  f.id = make_id(m, node);
  f.extended = true;
  f.dlc = d.dlc;
  std::int32_t mux = -1;
  for (std::size_t i = 2; i < n && i < d.nsig; ++i) {
    const SignalDef& s = d.sig[i];
    if (s.mux == kMuxer) mux = static_cast<std::int32_t>(to_raw(s, phys[i]));
  }
  for (std::size_t i = 2; i < n && i < d.nsig; ++i) {
    const SignalDef& s = d.sig[i];
    if (!signal_active(s, mux)) continue;
    set_bits(f, s.start, s.len, to_raw(s, phys[i]));
  }
  e2e_protect(f, counter);
  return f;
}

/// Physical value of signal i of a frame.
inline double unpack(const MessageDef& d, std::size_t i, const Frame& f) {
  const SignalDef& s = d.sig[i];
  return from_raw(s, get_bits(f, s.start, s.len));
}

// ---- packing from the probe's own scalar -------------------------------------------------------
// The probe packs with integer arithmetic from its pipeline's scalar (float on the M4F, Q31.32 on
// the M0): a signal's factor, offset and range become integers at compile time (RawScale), and a
// value's raw step is the exact rounding of value/factor, to nearest with ties away from zero, as
// to_raw's llround. to_raw computes (v − offset)/factor in double first; for a float, or a Q31.32
// value below 2¹⁷, the exact quotient is either a tie (which double keeps a tie: the factors'
// relative error is below half an ulp) or at least 2⁻³³ from one (the values' grid), far beyond
// double's error there: the raw steps are to_raw's (ProbePacking tests in test_can_packing.cpp).
// T = double (the host probe) keeps to_raw itself. No signal table is read at run time, so an
// image that packs only this way holds none of messages.hpp's tables.

/// A signal's scaling in integers: raw = round(v·num/2^shift) + off, clamped to [rmin, rmax].
/// Every factor of the table is 1/num (num ≤ 10 000) or 2^shift.
struct RawScale {
  std::int32_t rmin, rmax;
  std::int32_t off;
  std::uint16_t num;
  std::uint8_t shift;
  std::uint8_t start, len;
};

namespace detail {
/// Not constexpr: reached only for a table entry RawScale cannot represent, where it stops the
/// compile-time evaluation of raw_scale.
inline double unsupported_factor() { return 0; }

constexpr std::int64_t round_ct(double v) {
  const double a = v < 0 ? -v : v;
  auto i = static_cast<std::int64_t>(a);
  if (a - static_cast<double>(i) >= 0.5) ++i;
  return v < 0 ? -i : i;
}
}  // namespace detail

/// The integer scaling of a signal (for compile-time use: an unsupported factor does not compile).
constexpr RawScale raw_scale(const SignalDef& s) {
  RawScale k{0, 0, 0, 1, 0, s.start, s.len};
  if (s.factor >= 1) {
    while (static_cast<double>(1LL << k.shift) < s.factor) ++k.shift;
    if (static_cast<double>(1LL << k.shift) != s.factor) detail::unsupported_factor();
  } else {
    const std::int64_t n = detail::round_ct(1.0 / s.factor);
    const double err = static_cast<double>(n) * s.factor - 1.0;
    if (n <= 0 || n > 16383 || err > 1e-12 || err < -1e-12) detail::unsupported_factor();
    k.num = static_cast<std::uint16_t>(n);
  }
  const double off = -s.offset / s.factor;
  const std::int64_t o = detail::round_ct(off), lo = detail::round_ct((s.min - s.offset) / s.factor),
                     hi = detail::round_ct((s.max - s.offset) / s.factor);
  if (static_cast<double>(o) - off > 1e-9 || off - static_cast<double>(o) > 1e-9) detail::unsupported_factor();
  constexpr std::int64_t kI32 = 2147483647;
  if (o > kI32 || o < -kI32 || lo > kI32 || lo < -kI32 || hi > kI32 || hi < -kI32) detail::unsupported_factor();
  k.off = static_cast<std::int32_t>(o);
  k.rmin = static_cast<std::int32_t>(lo);
  k.rmax = static_cast<std::int32_t>(hi);
  return k;
}

namespace detail {
constexpr std::int64_t clamp_raw(std::int64_t r, const RawScale& k) {
  return r < k.rmin ? k.rmin : r > k.rmax ? k.rmax : r;
}

/// round(n + f) with an integer n and a fraction 0 ≤ f < 1 given by its comparisons with ½
/// (fz: f = 0; ge: f ≥ ½; le: f ≤ ½), ties away from zero.
constexpr std::int64_t round_plus(std::int64_t n, bool fz, bool ge, bool le) {
  if (n >= 0 || fz) return n + (ge ? 1 : 0);
  return n + 1 - (le ? 1 : 0);
}

/// The raw step of ±mag·2^e (mag < 2⁶³): round(±mag·2^e·num/2^shift + off), clamped, exactly
/// for mag below 2⁴⁹ (more significant bits are folded into a sticky bit first: a tie there is
/// not seen, which no float and no Q31.32 value below 2¹⁷ has).
constexpr std::int64_t scale_exact(bool neg, std::uint64_t mag, int e, const RawScale& k) {
  if (mag == 0) return clamp_raw(k.off, k);
  while (mag >= (std::uint64_t{1} << 49)) {
    mag = (mag >> 1) | (mag & 1u);
    ++e;
  }
  std::uint64_t p = mag * k.num;  // < 2⁶³
  e -= k.shift;
  std::uint64_t ip = 0;            // the integer part of |value|/factor
  bool fz = true, ge = false, le = true;
  if (e >= 0) {
    if (e >= 24 || (p >> (39 - e)) != 0) return neg ? k.rmin : k.rmax;  // ≥ 2³⁹: beyond every range
    ip = p << e;
  } else if (-e >= 64) {
    fz = false;  // 0 < |value| < 2⁶³·2⁻⁶⁴ = ½
  } else {
    const auto s = static_cast<unsigned>(-e);  // 1..63
    ip = p >> s;
    const std::uint64_t fr = p & ((std::uint64_t{1} << s) - 1u), half = std::uint64_t{1} << (s - 1u);
    fz = fr == 0;
    ge = fr >= half;
    le = fr <= half;
    if (ip >= (std::uint64_t{1} << 39)) return neg ? k.rmin : k.rmax;
  }
  const auto i = static_cast<std::int64_t>(ip);
  // +: off + i + f; −: off − i − f = (off − i − 1) + (1 − f), whose fraction compares the other way.
  const std::int64_t r = !neg ? round_plus(k.off + i, fz, ge, le)
                         : fz ? k.off - i
                              : round_plus(k.off - i - 1, false, le, ge);
  return clamp_raw(r, k);
}

/// The raw step of a float from its IEEE-754 fields (non-finite: rmin, as to_raw).
inline std::int64_t scale_float(float v, const RawScale& k) {
  std::uint32_t b = 0;
  static_assert(sizeof b == sizeof v, "binary32");
  __builtin_memcpy(&b, &v, sizeof b);
  const auto ex = static_cast<int>((b >> 23) & 0xFFu);
  if (ex == 0xFF) return k.rmin;
  const std::uint32_t m = b & 0x7FFFFFu;
  return ex == 0 ? scale_exact((b >> 31) != 0, m, -149, k)
                 : scale_exact((b >> 31) != 0, m | 0x800000u, ex - 150, k);
}

/// The raw step of a double from its IEEE-754 fields, integer arithmetic only.
inline std::int64_t scale_double_bits(double v, const RawScale& k) {
  std::uint64_t b = 0;
  static_assert(sizeof b == sizeof v, "binary64");
  __builtin_memcpy(&b, &v, sizeof b);
  const auto ex = static_cast<int>((b >> 52) & 0x7FFu);
  if (ex == 0x7FF) return k.rmin;
  const std::uint64_t m = b & ((std::uint64_t{1} << 52) - 1u);
  return ex == 0 ? scale_exact((b >> 63) != 0, m, -1074, k)
                 : scale_exact((b >> 63) != 0, m | (std::uint64_t{1} << 52), ex - 1075, k);
}

// Out of line at their call sites (one call each, the scaling a constant object): the packers' code
// is a call per signal, not the scaling inlined (flash, the M0's).
inline void put_raw(std::uint64_t& w, std::int64_t r, const RawScale& k) {
  w |= (static_cast<std::uint64_t>(r) & low_mask(k.len)) << k.start;
}
inline void put_q32(std::uint64_t& w, std::int64_t q, const RawScale& k) {
  const std::uint64_t mag = q < 0 ? 0 - static_cast<std::uint64_t>(q) : static_cast<std::uint64_t>(q);
  put_raw(w, scale_exact(q < 0, mag, -32, k), k);
}
inline void put_float(std::uint64_t& w, float v, const RawScale& k) { put_raw(w, scale_float(v, k), k); }
inline void put_double_bits(std::uint64_t& w, double v, const RawScale& k) { put_raw(w, scale_double_bits(v, k), k); }
inline void put_int(std::uint64_t& w, std::int64_t v, const RawScale& k) { put_raw(w, clamp_raw(v, k), k); }

/// Signal I of message M's scaling, one constant object each.
template <Msg M, std::size_t I>
inline constexpr RawScale kScaleOf = raw_scale(def(M).sig[I]);
}  // namespace detail

/// One frame of message M packed by signal index, each signal's scaling a compile-time constant.
/// Signals are ORed into the data word, so each is set once (none overlaps the E2E bits 0..11).
template <Msg M>
class Packer {
 public:
  explicit Packer(std::uint8_t node) : node_(node) {}

  /// A raw step already within the signal's range.
  template <std::size_t I>
  void raw(std::uint64_t r) {
    constexpr RawScale k = scale<I>();
    w_ |= (r & low_mask(k.len)) << k.start;
  }
  /// An integer signal (factor 1, offset 0), clamped to its range.
  template <std::size_t I>
  void integer(std::int64_t v) {
    constexpr RawScale k = scale<I>();
    static_assert(k.num == 1 && k.shift == 0 && k.off == 0, "integer(): a signal of factor 1 and offset 0");
    detail::put_int(w_, v, detail::kScaleOf<M, I>);
  }
  /// A count (factor 1, offset 0), saturating at the signal's maximum.
  template <std::size_t I>
  void count(std::uint64_t v) {
    constexpr RawScale k = scale<I>();
    static_assert(k.num == 1 && k.shift == 0 && k.off == 0 && k.rmin == 0, "count(): an unsigned integer signal");
    raw<I>(v < static_cast<std::uint64_t>(k.rmax) ? v : static_cast<std::uint64_t>(k.rmax));
  }
  /// A physical value in the probe's scalar (fixed::Q32, float or double).
  template <std::size_t I, class T>
  void value(const T& v) {
    (void)scale<I>();
    if constexpr (std::is_same_v<T, double>) {
      raw<I>(to_raw(def(M).sig[I], v));  // the host's double: to_raw itself
    } else if constexpr (std::is_same_v<T, float>) {
      detail::put_float(w_, v, detail::kScaleOf<M, I>);
    } else {
      static_assert(T::kFracBits == 32, "Q31.32");
      detail::put_q32(w_, v.raw(), detail::kScaleOf<M, I>);
    }
  }
  /// A value a record carries in double (fw/directional.hpp), on a probe whose scalar is T: with
  /// T = double to_raw itself, else from the double's bits (such a double holds a T exactly).
  template <std::size_t I, class T>
  void record(double v) {
    if constexpr (std::is_same_v<T, double>) {
      raw<I>(to_raw(def(M).sig[I], v));
    } else {
      (void)scale<I>();
      detail::put_double_bits(w_, v, detail::kScaleOf<M, I>);
    }
  }
  /// A time signal in seconds from integer ns, on a probe whose scalar is T: T = double as
  /// to_raw(1e-9·ns), else the exact rounding of ns/(10⁹·factor).
  template <std::size_t I, class T>
  void seconds_of_ns(std::int64_t ns) {
    if constexpr (std::is_same_v<T, double>) {
      raw<I>(to_raw(def(M).sig[I], 1e-9 * static_cast<double>(ns)));
    } else {
      constexpr RawScale k = scale<I>();
      static_assert(k.shift == 0 && k.off == 0 && 1000000000u % k.num == 0, "a factor of 10⁻ⁿ s");
      constexpr std::int64_t step = 1000000000 / k.num;  // ns per raw step
      const std::uint64_t mag = ns < 0 ? 0 - static_cast<std::uint64_t>(ns) : static_cast<std::uint64_t>(ns);
      const auto r = static_cast<std::int64_t>((mag + step / 2) / step);  // ties away from zero
      raw<I>(static_cast<std::uint64_t>(detail::clamp_raw(ns < 0 ? -r : r, k)));
    }
  }

  Frame finish(std::uint8_t counter) const {
    constexpr std::uint32_t kId = make_id(M, 0);  // constants: no table read at run time
    constexpr std::uint8_t kDlc = def(M).dlc;
    Frame f;
    f.id = kId | (node_ & 0x0Fu);
    f.extended = true;
    f.dlc = kDlc;
    for (std::size_t i = 0; i < kMaxDlc; ++i) f.data[i] = static_cast<std::uint8_t>(w_ >> (8u * i));
    e2e_protect(f, counter);
    return f;
  }

  template <std::size_t I>
  static constexpr RawScale scale() {
    static_assert(I >= 2 && I < def(M).nsig, "a signal of the message after its E2E fields");
    static_assert(def(M).sig[I].mux == kNoMux, "Packer does not take multiplexed signals");
    constexpr RawScale k = raw_scale(def(M).sig[I]);
    return k;
  }

 private:
  std::uint64_t w_ = 0;
  std::uint8_t node_;
};

}  // namespace mwd::fw::can
