#include "mwd/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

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

namespace {

/// φ(t) of a profile from φ0 = phi0 (rad) at t = 0: the one formula of each profile, used for a run
/// without a timeline and for every segment of one (at t − start_s).
double profile_phi_rad(Profile profile, double phi0, double amp_deg, double freq_hz, double amp2_deg, double freq2_hz,
                       double rps, double t) {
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

}  // namespace

double Scenario::phi_rad(double t) const {
  if (!timeline.empty()) return segment_state_at(t).phi_rad(t);
  return profile_phi_rad(profile, phi0_deg * kD2R, amp_deg, freq_hz, amp2_deg, freq2_hz, rps, t);
}

double SegmentState::phi_rad(double t) const {
  return profile_phi_rad(profile, phi_start_rad, amp_deg, freq_hz, amp2_deg, freq2_hz, rps, t - start_s);
}

double Scenario::duration_s() const {
  double d = 0;
  for (const Segment& g : timeline) d += g.duration_s;
  return d;
}

std::uint64_t Scenario::timeline_frames(double frame_period_s) const {
  if (timeline.empty() || !(frame_period_s > 0) || !std::isfinite(frame_period_s)) return 0;
  const double q = duration_s() / frame_period_s;
  if (!(q > 0)) return 0;
  if (q > 1e18) return 1000000000000000000ull;  // far beyond any run the CLI accepts (1e8 frames)
  const double whole = std::round(q);
  const double n = std::fabs(q - whole) <= 1e-9 * std::max(1.0, whole) ? whole : std::ceil(q);
  return static_cast<std::uint64_t>(n);
}

SegmentState Scenario::next_segment(const SegmentState* prev) const {
  const std::size_t i = prev ? prev->index + 1 : 0;
  const Segment& g = timeline[i];
  SegmentState st;
  st.index = i;
  st.start_s = prev ? prev->end_s : 0.0;
  st.end_s = st.start_s + g.duration_s;
  st.profile = g.profile.value_or(profile);
  st.phi0_deg = g.phi0_deg.value_or(phi0_deg);
  st.amp_deg = g.amp_deg.value_or(amp_deg);
  st.freq_hz = g.freq_hz.value_or(freq_hz);
  st.amp2_deg = g.amp2_deg.value_or(amp2_deg);
  st.freq2_hz = g.freq2_hz.value_or(freq2_hz);
  st.rps = g.rps.value_or(rps);
  st.vib_lat_g = g.vib_lat_g.value_or(0.0);
  st.vib_ax_g = g.vib_ax_g.value_or(0.0);
  st.shock_g = g.shock_g.value_or(0.0);
  st.shock_rate_hz = g.shock_rate_hz.value_or(0.0);
  if (g.flow) {
    st.flow = *g.flow;
  } else if (prev) {
    st.flow = prev->flow;
  } else {  // before the first segment that sets flow: that first value
    for (const Segment& h : timeline)
      if (h.flow) {
        st.flow = *h.flow;
        break;
      }
  }
  // Continuity: the first segment starts at phi0, every later one where the previous one ends
  // (every profile's formula is exactly φ0 at its own t = 0).
  st.phi_start_rad = prev ? prev->phi_rad(st.start_s) : st.phi0_deg * kD2R;
  return st;
}

SegmentState Scenario::segment_state_at(double t) const {
  // Walks the segments (no allocation): the last one whose start is <= t, the first for t < 0.
  SegmentState st = next_segment(nullptr);
  while (st.index + 1 < timeline.size() && !(t < st.end_s)) st = next_segment(&st);
  return st;
}

std::vector<SegmentState> Scenario::segments() const {
  std::vector<SegmentState> out;
  out.reserve(timeline.size());
  for (std::size_t i = 0; i < timeline.size(); ++i) out.push_back(next_segment(i ? &out.back() : nullptr));
  return out;
}

bool Scenario::has_flow() const {
  for (const Segment& g : timeline)
    if (g.flow) return true;
  return false;
}

bool Scenario::flow_at(double t) const { return has_flow() && segment_state_at(t).flow; }

std::size_t segment_index_at(const std::vector<SegmentState>& segs, double t) {
  if (segs.empty()) return 0;
  // The last segment whose start is <= t (the first one for t before 0).
  const auto it = std::upper_bound(segs.begin(), segs.end(), t,
                                   [](double v, const SegmentState& g) { return v < g.start_s; });
  return it == segs.begin() ? 0 : static_cast<std::size_t>(it - segs.begin()) - 1;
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
  // The timeline: each segment's effective values (the top-level ones may come from flags).
  const auto check = [](const SegmentState& g, double d, const char*& key) -> const char* {
    for (double v : {d, g.phi0_deg, g.amp_deg, g.freq_hz, g.amp2_deg, g.freq2_hz, g.rps, g.vib_lat_g, g.vib_ax_g,
                     g.shock_g, g.shock_rate_hz})
      if (!finite(v)) return "every number must be finite";
    key = "duration_s";
    if (!(d > 0)) return "must be > 0 s";
    key = "freq_hz";
    if (g.freq_hz < 0 || g.freq_hz > 100) return "must be within 0..100 Hz";
    if (g.profile == Profile::kStickSlip && g.freq_hz <= 0) return "stick_slip needs freq_hz > 0";
    key = "freq2_hz";
    if (g.freq2_hz < 0 || g.freq2_hz > 100) return "must be within 0..100 Hz";
    key = "rps";
    if (std::fabs(g.rps) > 20) return "must be within -20..20";
    key = "amp_deg";
    if (std::fabs(g.amp_deg) > 360) return "must be within -360..360";
    key = "amp2_deg";
    if (std::fabs(g.amp2_deg) > 360) return "must be within -360..360";
    key = "vib_lat_g";
    if (g.vib_lat_g < 0 || g.vib_lat_g > 50) return "must be within 0..50 g";
    key = "vib_ax_g";
    if (g.vib_ax_g < 0 || g.vib_ax_g > 50) return "must be within 0..50 g";
    key = "shock_g";
    if (g.shock_g < 0 || g.shock_g > 1000) return "must be within 0..1000 g";
    key = "shock_rate_hz";
    if (g.shock_rate_hz < 0 || g.shock_rate_hz > 100) return "must be within 0..100 Hz";
    return nullptr;
  };
  thread_local char msg[160];  // the message names the segment: kept here for the const char* return
  const std::vector<SegmentState> segs = s.segments();
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const char* key = nullptr;
    if (const char* why = check(segs[i], s.timeline[i].duration_s, key)) {
      static_cast<void>(std::snprintf(msg, sizeof msg, "timeline segment %zu (counted from 0): %s%s%s", i,
                                      key ? key : "", key ? ": " : "", why));
      return msg;
    }
  }
  if (!segs.empty() && !(segs.back().end_s < 1e9)) return "the timeline must last less than 1e9 s";
  double shocks = 0;  // the model draws every shock instant up front
  for (const SegmentState& g : segs) shocks += g.shock_rate_hz * (g.end_s - g.start_s);
  if (shocks > 1e6) return "the timeline's shocks (shock_rate_hz x duration_s, summed) must be at most 1e6";
  return nullptr;
}

}  // namespace mwd::sim
