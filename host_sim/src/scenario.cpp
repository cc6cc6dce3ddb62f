#include "mwd/sim/scenario.hpp"

#include <cmath>
#include <cstdlib>

namespace mwd::sim {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kD2R = kPi / 180.0;
bool finite(double v) { return std::isfinite(v); }
}  // namespace

const char* to_string(Profile p) {
  switch (p) {
    case Profile::kStatic: return "static";
    case Profile::kSine: return "sine";
    case Profile::kTwoSine: return "two_sine";
    case Profile::kRotate: return "rotate";
    case Profile::kStickSlip: return "stick_slip";
  }
  return "?";
}

bool profile_from_name(const std::string& s, Profile& out) {
  for (Profile p : {Profile::kStatic, Profile::kSine, Profile::kTwoSine, Profile::kRotate, Profile::kStickSlip}) {
    if (s == to_string(p)) {
      out = p;
      return true;
    }
  }
  return false;
}

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kStuck: return "stuck";
    case FaultKind::kDrop: return "drop";
    case FaultKind::kSaturate: return "saturate";
    case FaultKind::kSpike: return "spike";
    case FaultKind::kLate: return "late";
    case FaultKind::kBrownout: return "brownout";
  }
  return "?";
}

const char* parse_fault(const std::string& s, Fault& out) {
  std::vector<std::string> parts;
  std::size_t pos = 0;
  while (true) {
    const std::size_t e = s.find(':', pos);
    parts.push_back(s.substr(pos, e == std::string::npos ? std::string::npos : e - pos));
    if (e == std::string::npos) break;
    pos = e + 1;
  }
  if (parts.size() < 2 || parts.size() > 4) return "expected kind:channel[:t0_s[:t1_s]]";
  Fault f;
  bool found = false;
  for (FaultKind k : {FaultKind::kStuck, FaultKind::kDrop, FaultKind::kSaturate, FaultKind::kSpike, FaultKind::kLate,
                      FaultKind::kBrownout}) {
    if (parts[0] == to_string(k)) {
      f.kind = k;
      found = true;
    }
  }
  if (!found) return "unknown fault kind (stuck, drop, saturate, spike, late, brownout)";
  if (!algo::channel_from_name(parts[1], f.channel)) return "unknown channel (gx gy gz mx my mz vsup temp)";
  auto num = [](const std::string& t, double& v) {
    char* end = nullptr;
    v = std::strtod(t.c_str(), &end);
    return !t.empty() && end == t.c_str() + t.size() && std::isfinite(v) && v >= 0;
  };
  if (parts.size() >= 3 && !num(parts[2], f.t0_s)) return "t0_s must be a number >= 0";
  if (parts.size() == 4 && (!num(parts[3], f.t1_s) || f.t1_s <= f.t0_s)) return "t1_s must be a number > t0_s";
  // Without t1_s: t0_s below the default end, or the window would be empty (a fault never injected).
  if (!(f.t0_s < f.t1_s)) return "t0_s must be below 1e30 s (the default t1_s)";
  out = f;
  return nullptr;
}

double Scenario::phi_rad(double t) const {
  const double phi0 = phi0_deg * kD2R;
  switch (profile) {
    case Profile::kStatic: return phi0;
    case Profile::kSine: return phi0 + amp_deg * kD2R * std::sin(2 * kPi * freq_hz * t);
    case Profile::kTwoSine:
      return phi0 + amp_deg * kD2R * std::sin(2 * kPi * freq_hz * t) +
             amp2_deg * kD2R * std::sin(2 * kPi * freq2_hz * t);
    case Profile::kRotate: return phi0 + 2 * kPi * rps * t;
    case Profile::kStickSlip: {
      // Rate ω(t) = ω̄·(8/3)·((1 − cos Ωt)/2)²: from 0 (stick) to 8/3·ω̄ (slip), mean ω̄.
      // Its integral: ω̄·t − (4/3)(ω̄/Ω) sin Ωt + (1/6)(ω̄/Ω) sin 2Ωt.
      const double w = 2 * kPi * rps, W = 2 * kPi * freq_hz;
      return phi0 + w * t - (4.0 / 3.0) * (w / W) * std::sin(W * t) + (1.0 / 6.0) * (w / W) * std::sin(2 * W * t);
    }
  }
  return phi0;
}

double Scenario::inc_rad(double t) const { return (inc_deg + inc_rate_deg_s * t) * kD2R; }
double Scenario::azi_rad(double t) const { return (azi_deg + azi_rate_deg_s * t) * kD2R; }

const char* validate(const Scenario& s) {
  for (double v : {s.phi0_deg, s.amp_deg, s.freq_hz, s.amp2_deg, s.freq2_hz, s.rps, s.inc_deg, s.azi_deg,
                   s.inc_rate_deg_s, s.azi_rate_deg_s, s.dip_deg, s.btotal_nT, s.gtotal_g, s.temp_c, s.temp_rate_c_s,
                   s.vsup_v, s.brownout_v, s.late_s, s.noise_g, s.noise_nT})
    if (!finite(v)) return "every scenario number must be finite";
  if (s.inc_deg < 0 || s.inc_deg > 180) return "--inc-deg must be within 0..180";
  if (s.dip_deg < -90 || s.dip_deg > 90) return "--dip-deg must be within -90..90";
  if (s.btotal_nT < 1000 || s.btotal_nT > 100000) return "--btotal-nT must be within 1000..100000";
  if (s.gtotal_g < 0.5 || s.gtotal_g > 1.5) return "G-total must be within 0.5..1.5 g";
  if (s.freq_hz < 0 || s.freq_hz > 100 || s.freq2_hz < 0 || s.freq2_hz > 100) return "--freq-hz must be within 0..100";
  if (s.profile == Profile::kStickSlip && s.freq_hz <= 0) return "stick_slip needs --freq-hz > 0";
  if (std::fabs(s.rps) > 20) return "--rps must be within -20..20";
  if (std::fabs(s.amp_deg) > 360 || std::fabs(s.amp2_deg) > 360) return "--amp-deg must be within -360..360";
  if (s.noise_g < 0 || s.noise_g > 0.1 || s.noise_nT < 0 || s.noise_nT > 5000) return "noise must be >= 0 and sane";
  if (s.vsup_v <= 0 || s.vsup_v > 60) return "supply must be within 0..60 V";
  if (s.temp_c < -60 || s.temp_c > 250) return "temperature must be within -60..250 C";
  if (s.late_s < 0 || s.late_s > 1) return "late delay must be within 0..1 s";
  return nullptr;
}

}  // namespace mwd::sim
