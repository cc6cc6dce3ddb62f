#include "mwd/sim/calib_cli.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "mwd/fw/calib_blob.hpp"
#include "mwd/sim/calib_json.hpp"
#include "mwd/sim/cli.hpp"
#include "mwd/sim/out_file.hpp"

namespace mwd::sim {

namespace {

constexpr const char* kMe = "mwd-sim calib";
constexpr int kUsage = 2, kRefused = 3;
constexpr std::size_t kMaxInput = std::size_t{1} << 20;
constexpr const char* kFixJson = "fix the calibration JSON (docs/calibration.md, \"The JSON file\")";

int fail(int rc, const std::string& what, const char* todo) {
  std::fprintf(stderr, "%s: %s; %s\n", kMe, what.c_str(), todo);
  return rc;
}

std::string quoted(const std::string& name) {
  return name == "-" ? "stdin" : "'" + name + "'";
}

/// Reads all of `name` ("-" = stdin) into `out`: 0, or the exit status (reported).
int read_input(const std::string& name, std::string& out) {
  FileHandle in;
  if (!in.open_in(name))
    return fail(kUsage, "cannot open " + quoted(name) + ": " + std::strerror(errno), "check the path");
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, in.f)) > 0) {
    out.append(buf, n);
    if (out.size() > kMaxInput)
      return fail(kRefused, quoted(name) + " is larger than 1 MiB",
                  "give a calibration JSON file or blob (a few kB)");
  }
  if (std::ferror(in.f) != 0)
    return fail(kUsage, "cannot read " + quoted(name) + ": " + std::strerror(errno), "check the file");
  return 0;
}

/// Writes `data` to `name` ("-" = stdout) so that a failure leaves an existing file as it was: a
/// regular file (or a new one) is written to a temporary file next to it, then renamed over it.
/// A device or FIFO is written in place (a FIFO waits for its reader). A dangling symbolic link is
/// refused (replacing it by a file would lose the link). 0, or the exit status (reported).
int write_output(const std::string& name, const std::string& data) {
  const char* todo = "check the directory exists, is writable and has space";
  if (name == "-") {
    if (std::fwrite(data.data(), 1, data.size(), stdout) != data.size() || std::fflush(stdout) != 0)
      return fail(kUsage, "cannot write to stdout", todo);
    return 0;
  }
  char resolved[PATH_MAX];  // through a symlink: replace its target, not the link
  const std::string target = ::realpath(name.c_str(), resolved) != nullptr ? std::string(resolved) : name;
  struct stat st {};
  if (target == name && ::lstat(name.c_str(), &st) == 0 && S_ISLNK(st.st_mode))  // realpath failed on it
    return fail(kUsage, quoted(name) + " is a symbolic link to nothing (a dangling link)",
                "give the file the link should name, or remove the link");
  const bool exists = ::stat(target.c_str(), &st) == 0;
  if (exists && S_ISDIR(st.st_mode))
    return fail(kUsage, quoted(name) + " is a directory", "give a file name");
  if (exists && !S_ISREG(st.st_mode)) {
    FileHandle out;
    if (!out.open_out(target) || std::fwrite(data.data(), 1, data.size(), out.f) != data.size() ||
        !out.close())
      return fail(kUsage, "cannot write " + quoted(name), todo);
    return 0;
  }
  const std::string tmp_name = target + ".tmp-XXXXXX";
  std::vector<char> tmp(tmp_name.c_str(), tmp_name.c_str() + tmp_name.size() + 1);
  const int fd = ::mkstemp(tmp.data());
  if (fd < 0) return fail(kUsage, "cannot create " + quoted(name) + ": " + std::strerror(errno), todo);
  const mode_t umask_now = ::umask(0);  // mkstemp's file is 0600: give it the mode the output should have
  static_cast<void>(::umask(umask_now));
  bool ok = ::fchmod(fd, exists ? (st.st_mode & 07777) : (0666 & ~umask_now)) == 0;
  for (std::size_t at = 0; ok && at < data.size();) {
    const ssize_t w = ::write(fd, data.data() + at, data.size() - at);
    if (w <= 0) {
      ok = false;
    } else {
      at += static_cast<std::size_t>(w);
    }
  }
  ok = ::fsync(fd) == 0 && ok;
  ok = ::close(fd) == 0 && ok;
  ok = ok && std::rename(tmp.data(), target.c_str()) == 0;
  if (!ok) {
    const int e = errno;
    static_cast<void>(::unlink(tmp.data()));  // the output, if any, is as it was
    return fail(kUsage, "cannot write " + quoted(name) + ": " + std::strerror(e), todo);
  }
  return 0;
}

std::uint32_t blob_crc(const std::vector<std::uint8_t>& b) {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < 4; ++i)
    v |= static_cast<std::uint32_t>(b[fw::kCalibBlobSize - 4 + i]) << (8 * i);
  return v;
}

/// The blob of `cal`, checked as the probe checks it: "" or why the probe would refuse it.
std::string make_blob(const algo::Calibration<double>& cal, std::vector<std::uint8_t>& blob) {
  blob.assign(fw::kCalibBlobSize, 0);
  static_cast<void>(fw::serialize_calibration(cal, blob.data(), blob.size()));
  algo::Calibration<double> back;
  algo::CalibrationIssue issue;
  const fw::BlobStatus st = fw::deserialize_calibration(blob.data(), blob.size(), back, &issue);
  if (st == fw::BlobStatus::kOk) return "";
  // It passed the checks in double: the rounding to binary32 pushed a value past a limit.
  char what[128] = "(blob) refused";
  if (st == fw::BlobStatus::kBadValue) fw::format_issue(issue, what, sizeof what);
  return std::string(what) + " once rounded to binary32 as the blob stores it";
}

const char* blob_advice(fw::BlobStatus st) {
  if (st == fw::BlobStatus::kBadVersion)
    return "the blob is from a newer tool: read it with that tool's mwd-sim";
  if (st == fw::BlobStatus::kBadValue) return "this calibration must not be used: convert the lab JSON again";
  return "not a calibration blob, or a damaged one: read it from the probe again, or re-flash it from the "
         "lab JSON";
}

void print_summary(const algo::Calibration<double>& c, const char* what,
                   const std::vector<std::uint8_t>& blob, std::size_t ignored) {
  std::printf("ok\n%s, format version %u, serial %u\n", what, static_cast<unsigned>(fw::kCalibBlobVersion),
              static_cast<unsigned>(c.serial));
  std::printf("blob: %zu bytes, CRC-32 0x%08X", blob.size(), static_cast<unsigned>(blob_crc(blob)));
  if (ignored > 0) std::printf(" (%zu bytes after it ignored, as the probe does)", ignored);
  std::printf("\ntemperature: reference %g C, calibrated range %g to %g C\n", c.temp_ref_c, c.temp_min_c,
              c.temp_max_c);
  if (c.ratiometric)
    std::printf("ratiometric: yes, nominal supply %g V\n", c.vsup_nominal_v);
  else
    std::printf("ratiometric: no\n");
  auto triad = [&c](const char* name, const algo::TriadCal<double>& t, const char* unit) {
    std::printf("%s at %g C: bias x %g, y %g, z %g %s; scale x %.7f, y %.7f, z %.7f\n", name, c.temp_ref_c,
                t.bias[0].c[0], t.bias[1].c[0], t.bias[2].c[0], unit, t.scale[0].c[0], t.scale[1].c[0],
                t.scale[2].c[0]);
  };
  triad("accel", c.accel, "g");
  triad("mag", c.mag, "nT");
}

int from_json(const CalibCli& cc) {
  std::string text;
  if (const int rc = read_input(cc.json_in, text)) return rc;
  algo::Calibration<double> cal;
  std::string error;
  if (!calibration_from_json(text, cal, error))
    return fail(kRefused, quoted(cc.json_in) + ": " + error, kFixJson);
  std::vector<std::uint8_t> blob;
  error = make_blob(cal, blob);
  if (!error.empty()) return fail(kRefused, quoted(cc.json_in) + ": " + error, kFixJson);
  if (cc.app->count("--blob-out") == 0) {
    print_summary(cal, "calibration JSON", blob, 0);
    return 0;
  }
  if (const int rc = write_output(cc.blob_out, std::string(blob.begin(), blob.end()))) return rc;
  std::printf("wrote %zu bytes to %s: calibration blob format version %u, CRC-32 0x%08X, serial %u\n",
              blob.size(), quoted(cc.blob_out).c_str(), static_cast<unsigned>(fw::kCalibBlobVersion),
              static_cast<unsigned>(blob_crc(blob)), static_cast<unsigned>(cal.serial));
  return 0;
}

int from_blob(const CalibCli& cc) {
  std::string bytes;
  if (const int rc = read_input(cc.blob_in, bytes)) return rc;
  const std::vector<std::uint8_t> in(bytes.begin(), bytes.end());
  algo::Calibration<double> cal;
  algo::CalibrationIssue issue;
  const fw::BlobStatus st = fw::deserialize_calibration(in.data(), in.size(), cal, &issue);
  if (st != fw::BlobStatus::kOk) {
    std::string what = quoted(cc.blob_in) + ": calibration blob refused: " + fw::to_string(st);
    if (st == fw::BlobStatus::kBadValue) {
      char why[128];
      fw::format_issue(issue, why, sizeof why);
      what += std::string(" (") + why + ")";
    }
    if (st == fw::BlobStatus::kTooShort)
      what +=
          " (" + std::to_string(in.size()) + " bytes; a blob is " + std::to_string(fw::kCalibBlobSize) + ")";
    return fail(kRefused, what, blob_advice(st));
  }
  // The JSON must give back this very blob (it does: binary32 values are doubles, written with
  // round-trip precision); checked, so that nothing is written that would not.
  const std::string json = calibration_to_json(cal);
  algo::Calibration<double> again;
  std::string error;
  std::vector<std::uint8_t> blob;
  if (!calibration_from_json(json, again, error) || !(error = make_blob(again, blob)).empty() ||
      !std::equal(blob.begin(), blob.end(), in.begin()))
    return fail(kRefused,
                quoted(cc.blob_in) + ": its JSON does not convert back to the same blob" +
                    (error.empty() ? "" : " (" + error + ")"),
                "report this blob as a bug");
  if (cc.app->count("--json-out") == 0) {
    print_summary(cal, "calibration blob", blob, in.size() - fw::kCalibBlobSize);
    return 0;
  }
  if (const int rc = write_output(cc.json_out, json)) return rc;
  if (cc.json_out != "-")
    std::printf(
        "wrote %zu bytes to %s: calibration JSON of blob format version %u, CRC-32 0x%08X, serial %u\n",
        json.size(), quoted(cc.json_out).c_str(), static_cast<unsigned>(fw::kCalibBlobVersion),
        static_cast<unsigned>(blob_crc(blob)), static_cast<unsigned>(cal.serial));
  return 0;
}

}  // namespace

CLI::App* add_calib_subcommand(CLI::App& app, CalibCli& cc) {
  CLI::App* c = app.add_subcommand(
      "calib", "Convert a lab calibration JSON to the probe's flash blob and back, or check either");
  cc.app = c;
  c->add_option("--json-in", cc.json_in, "Calibration JSON file (docs/calibration.md), or - for stdin")
      ->type_name("FILE");
  c->add_option("--blob-in", cc.blob_in,
                "Calibration blob (300 bytes, e.g. read from a probe), or - for stdin")
      ->type_name("FILE");
  c->add_option("--blob-out", cc.blob_out, "With --json-in: write the blob here (replaced only on success)")
      ->type_name("FILE");
  c->add_option("--json-out", cc.json_out,
                "With --blob-in: write the JSON here (replaced only on success), or - for stdout")
      ->type_name("FILE");
  c->footer(
      "Exactly one of --json-in/--blob-in; with no output option, check it and print 'ok' and a summary.\n"
      "The blob holds binary32: JSON -> blob rounds every number; blob -> JSON -> blob is byte-identical.\n"
      "Exit status: 0 ok; 3 the input is refused (the reason on stderr; no output written);\n"
      "2 usage error, unreadable input or unwritable output.");
  return c;
}

int calib_main(const CalibCli& cc) {
  const bool json_in = cc.app->count("--json-in") > 0, blob_in = cc.app->count("--blob-in") > 0;
  if (json_in == blob_in)
    return fail(kUsage, json_in ? "both --json-in and --blob-in given" : "no input given",
                "give exactly one of --json-in FILE or --blob-in FILE");
  if (cc.app->count("--blob-out") > 0 && !json_in)
    return fail(kUsage, "--blob-out goes with --json-in", "to turn a blob into JSON use --json-out");
  if (cc.app->count("--json-out") > 0 && !blob_in)
    return fail(kUsage, "--json-out goes with --blob-in", "to turn JSON into a blob use --blob-out");
  if (cc.app->count("--blob-out") > 0 && cc.blob_out == "-")
    return fail(kUsage, "--blob-out - : the blob is binary", "give a file name");
  PathCheck paths;
  paths.input("--json-in", cc.json_in);
  paths.input("--blob-in", cc.blob_in);
  paths.output("--blob-out", cc.blob_out);
  paths.output("--json-out", cc.json_out);
  if (const std::string clash = paths.conflict(); !clash.empty()) {
    std::fprintf(stderr, "%s: %s\n", kMe, clash.c_str());
    return kUsage;
  }
  return json_in ? from_json(cc) : from_blob(cc);
}

}  // namespace mwd::sim
