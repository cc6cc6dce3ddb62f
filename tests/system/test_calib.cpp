// mwd-sim calib as a field engineer meets it: the lab JSON into the flash blob and back, checks of
// either, refusals that leave the output alone, usage errors (docs/calibration.md, "Converting and
// inspecting").
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "../common/test_util.hpp"
#include "mwd/fw/calib_blob.hpp"
#include "mwd/sim/calib_json.hpp"

using namespace mwd::test;

namespace {

const std::string kSim = MWD_SIM_EXE;
const std::string kExample = std::string(MWD_SOURCE_DIR) + "/host_sim/data/calibration_example.json";

std::string path(const std::string& name) {
  return temp_dir() + "/" + name;
}

RunResult calib(const std::string& args) {
  return run(kSim + " calib " + args);
}

/// Every number of a calibration with its key path, in the blob's order.
std::vector<std::pair<std::string, double>> numbers(const mwd::algo::Calibration<double>& c) {
  std::vector<std::pair<std::string, double>> v = {{"serial", c.serial},
                                                   {"temp_ref_c", c.temp_ref_c},
                                                   {"temp_min_c", c.temp_min_c},
                                                   {"temp_max_c", c.temp_max_c},
                                                   {"ratiometric", c.ratiometric ? 1.0 : 0.0},
                                                   {"vsup_nominal_v", c.vsup_nominal_v}};
  auto triad = [&v](const std::string& name, const char* bias, const mwd::algo::TriadCal<double>& t) {
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t k = 0; k < 4; ++k) {
        const std::string at = "[" + std::to_string(i) + "][" + std::to_string(k) + "]";
        v.emplace_back(name + "." + bias + at, t.bias[i].c[k]);
        v.emplace_back(name + ".scale" + at, t.scale[i].c[k]);
      }
    for (Eigen::Index i = 0; i < 3; ++i)
      for (Eigen::Index k = 0; k < 3; ++k)
        v.emplace_back(name + ".misalignment[" + std::to_string(i) + "][" + std::to_string(k) + "]",
                       t.misalignment(i, k));
  };
  triad("accel", "bias_g", c.accel);
  triad("mag", "bias_nT", c.mag);
  return v;
}

mwd::algo::Calibration<double> read_json(const std::string& file) {
  mwd::algo::Calibration<double> c;
  std::string error;
  EXPECT_TRUE(mwd::sim::calibration_from_json(read_file(file), c, error)) << file << ": " << error;
  return c;
}

/// The example converted once (the blob the other tests start from).
std::string example_blob() {
  std::string B = path("example.bin");
  const RunResult r = calib("--json-in " + kExample + " --blob-out " + B);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return B;
}

std::size_t temp_files_left() {
  std::size_t n = 0;
  for (const auto& e : std::filesystem::directory_iterator(temp_dir()))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) ++n;
  return n;
}

}  // namespace

TEST(Calib, ExampleJsonBecomesTheBlobTheProbeAcceptsWithTheJsonValuesInBinary32) {
  const std::string B = path("example.bin");
  const RunResult r = calib("--json-in " + kExample + " --blob-out " + B);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string bytes = read_file(B);
  ASSERT_EQ(bytes.size(), mwd::fw::kCalibBlobSize);

  // Exactly serialize_calibration's bytes of what the JSON reader produced.
  const mwd::algo::Calibration<double> ref = read_json(kExample);
  std::uint8_t expected[mwd::fw::kCalibBlobSize];
  ASSERT_EQ(mwd::fw::serialize_calibration(ref, expected, sizeof expected), sizeof expected);
  EXPECT_EQ(bytes, std::string(expected, expected + sizeof expected));
  char crc[16];
  static_cast<void>(std::snprintf(crc, sizeof crc, "0x%02X%02X%02X%02X", expected[299], expected[298],
                                  expected[297], expected[296]));
  EXPECT_EQ(r.out, "wrote 300 bytes to '" + B + "': calibration blob format version 1, CRC-32 " + crc +
                       ", serial 20417\n");

  // The probe's reader accepts it, every value the JSON's rounded to binary32 (and no closer).
  const std::vector<std::uint8_t> blob(bytes.begin(), bytes.end());
  mwd::algo::Calibration<double> back;
  ASSERT_EQ(mwd::fw::deserialize_calibration(blob.data(), blob.size(), back), mwd::fw::BlobStatus::kOk);
  const auto want = numbers(ref), got = numbers(back);
  ASSERT_EQ(got.size(), 6u + 2u * 33u);
  std::size_t rounded = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(got[i].second, static_cast<double>(static_cast<float>(want[i].second))) << want[i].first;
    if (got[i].second != want[i].second) ++rounded;
  }
  EXPECT_GT(rounded, 10u) << "the example should exercise the binary32 rounding";

  // stdin gives the same blob.
  const RunResult s =
      run("cat " + kExample + " | " + kSim + " calib --json-in - --blob-out " + path("stdin.bin"));
  ASSERT_EQ(s.exit_code, 0) << s.err;
  EXPECT_EQ(read_file(path("stdin.bin")), bytes);
}

TEST(Calib, BlobToJsonToBlobIsByteIdenticalAndTheJsonHoldsTheBlobsValues) {
  const std::string B = example_blob(), J = path("back.json"), B2 = path("back.bin");
  const std::string before = read_file(B);
  write_file("back.bin", "an older blob, to be replaced");
  RunResult r = calib("--blob-in " + B + " --json-out " + J);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote "), std::string::npos) << r.out;
  r = calib("--json-in " + J + " --blob-out " + B2);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(B2), before);

  const std::vector<std::uint8_t> blob(before.begin(), before.end());
  mwd::algo::Calibration<double> decoded;
  ASSERT_EQ(mwd::fw::deserialize_calibration(blob.data(), blob.size(), decoded), mwd::fw::BlobStatus::kOk);
  const auto want = numbers(decoded), got = numbers(read_json(J));
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(got[i].second, want[i].second) << want[i].first;

  // --json-out - writes the same JSON on stdout, and only it.
  r = calib("--blob-in " + B + " --json-out -");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.out, read_file(J));
}

TEST(Calib, TheSimulatedSensorsLabBlobSurvivesBlobJsonBlob) {
  for (const char* seed : {"1", "7"}) {
    const std::string X = path("lab.bin"), Y = path("lab.json"), Z = path("lab2.bin");
    const RunResult w =
        run(kSim + " run --frames 1 --format none --seed " + seed + " --write-calib-blob " + X);
    ASSERT_EQ(w.exit_code, 0) << w.err;
    ASSERT_EQ(read_file(X).size(), 300u);
    RunResult r = calib("--blob-in " + X + " --json-out " + Y);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = calib("--json-in " + Y + " --blob-out " + Z);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(read_file(Z), read_file(X)) << "seed " << seed;
  }
}

TEST(Calib, CheckOnlyPrintsOkAndTheSummary) {
  const std::string B = example_blob();
  for (const std::string& in : {"--blob-in " + B, "--json-in " + kExample}) {
    const RunResult r = calib(in);
    ASSERT_EQ(r.exit_code, 0) << in << ": " << r.err;
    EXPECT_EQ(r.out.rfind("ok\n", 0), 0u) << r.out;
    for (const char* s : {"format version 1, serial 20417", "blob: 300 bytes, CRC-32 0x",
                          "temperature: reference 25 C, calibrated range -20 to 175 C",
                          "ratiometric: yes, nominal supply 24 V",
                          "accel at 25 C: bias x 0.00037, y -0.00021, z 0.00052 g; scale x 1.00042",
                          "mag at 25 C: bias x 68.4, y -72.9, z 41.6 nT; scale x 1.00158"})
      EXPECT_NE(r.out.find(s), std::string::npos) << in << ": no '" << s << "' in\n" << r.out;
  }
}

TEST(Calib, RefusedInputExits3WithTheReasonAndLeavesTheOutputUntouched) {
  const std::string blob = read_file(example_blob()), json = read_file(kExample);
  std::string flipped = blob;
  flipped[100] = static_cast<char>(flipped[100] ^ 0x01);
  std::string bad_magic = blob;
  bad_magic[0] = 'X';
  std::string bad_value = blob;  // temp_max_c (bytes 20..23) a NaN, the CRC made right again
  for (std::size_t i = 0; i < 4; ++i) bad_value[20 + i] = "\x00\x00\xC0\x7F"[i];
  {
    const auto* p = reinterpret_cast<const std::uint8_t*>(bad_value.data());
    const std::uint32_t crc = mwd::fw::crc32_ieee(p, mwd::fw::kCalibBlobSize - 4);
    for (std::size_t i = 0; i < 4; ++i)
      bad_value[mwd::fw::kCalibBlobSize - 4 + i] = static_cast<char>((crc >> (8 * i)) & 0xFFu);
  }
  std::string no_format = json;
  no_format.erase(no_format.find("\"format\""), std::string("\"format\": \"mwd-calibration\",").size());
  std::string nan = json;
  nan.replace(nan.find("68.4"), 4, "NaN");
  std::string rounds_away = json;  // distinct in double, one binary32 value: the probe would refuse it
  rounds_away.replace(rounds_away.find("\"temp_min_c\": -20.0"), 19, "\"temp_min_c\": 100.000001");
  rounds_away.replace(rounds_away.find("\"temp_max_c\": 175.0"), 19, "\"temp_max_c\": 100.000002");
  struct Case {
    const char* name;
    bool is_blob;
    std::string bytes;
    std::vector<std::string> says;
  };
  const std::vector<Case> cases = {
      {"one byte flipped", true, flipped, {"calibration blob refused: bad CRC"}},
      {"truncated", true, blob.substr(0, 150), {"calibration blob refused: too short", "150 bytes"}},
      {"bad magic", true, bad_magic, {"calibration blob refused: bad magic"}},
      {"NaN in the blob", true, bad_value, {"calibration blob refused: bad value (temp_max_c: not a finite number)"}},
      {"NaN", false, nan, {"mag.bias_nT[0][0]: JSON parse error"}},
      {"missing key", false, no_format, {"format: missing"}},
      {"syntax error", false, json.substr(0, json.size() / 2), {"JSON parse error"}},
      {"valid only in double",
       false,
       rounds_away,
       {"temp_max_c: must be greater than temp_min_c", "binary32"}},
  };
  const std::string kept = "a good output that must survive\n";
  for (const Case& c : cases) {
    const std::string in = write_file("bad_input", c.bytes), out = write_file("kept_output", kept);
    const std::string conv =
        c.is_blob ? "--blob-in " + in + " --json-out " + out : "--json-in " + in + " --blob-out " + out;
    for (const std::string& args : {conv, (c.is_blob ? "--blob-in " : "--json-in ") + in}) {
      const RunResult r = calib(args);
      EXPECT_EQ(r.exit_code, 3) << c.name << " (" << args << "): " << r.err;
      EXPECT_EQ(r.err.rfind("mwd-sim calib: '" + in + "': ", 0), 0u) << c.name << ": " << r.err;
      for (const std::string& s : c.says)
        EXPECT_NE(r.err.find(s), std::string::npos) << c.name << ": " << r.err;
      EXPECT_EQ(r.out, "") << c.name;
      EXPECT_EQ(read_file(out), kept) << c.name;
    }
  }
  // To stdout: nothing on it.
  const RunResult r = calib("--blob-in " + write_file("bad_input", flipped) + " --json-out -");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(temp_files_left(), 0u);
}

// A coefficient that takes a polynomial out of its plausible range somewhere in the calibrated
// temperatures (here a magnetometer scale c3 of 1e5) is refused, JSON and blob alike, naming the
// coefficient and the temperature; every calibration shipped in the repository still passes.
TEST(Calib, ImplausiblePolynomialIsRefusedNamingTheCoefficientAndTheTemperature) {
  const std::string json = read_file(kExample);
  const std::string row = "[1.00158, -2.4e-5, 1.1e-7, 0.0]";
  ASSERT_NE(json.find(row), std::string::npos);
  std::string absurd = json;
  absurd.replace(absurd.find(row), row.size(), "[1.00158, -2.4e-5, 1.1e-7, 1e5]");
  mwd::algo::Calibration<double> c = read_json(kExample);
  c.mag.scale[0].c[3] = 1e5;
  std::string blob(mwd::fw::kCalibBlobSize, '\0');
  ASSERT_EQ(mwd::fw::serialize_calibration(c, reinterpret_cast<std::uint8_t*>(blob.data()), blob.size()),
            mwd::fw::kCalibBlobSize);
  const std::string why = "mag.scale[0][3]: scale leaves [0.5, 2] at -20.0 C";
  const RunResult j = calib("--json-in " + write_file("absurd.json", absurd));
  EXPECT_EQ(j.exit_code, 3) << j.err;
  EXPECT_NE(j.err.find(why), std::string::npos) << j.err;
  const RunResult b = calib("--blob-in " + write_file("absurd.bin", blob));
  EXPECT_EQ(b.exit_code, 3) << b.err;
  EXPECT_NE(b.err.find("calibration blob refused: bad value (" + why + ")"), std::string::npos) << b.err;
  // The probe refuses it at boot too and runs uncalibrated.
  const RunResult r = run(kSim + " run --frames 2 --calib-blob " + write_file("absurd.bin", blob));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE((r.out + r.err).find(why), std::string::npos) << r.out << r.err;
  for (const std::string& shipped : {kExample, std::string(MWD_SOURCE_DIR) + "/tests/fuzz/corpus/calib_json/example.json"}) {
    const RunResult ok = calib("--json-in " + shipped);
    EXPECT_EQ(ok.exit_code, 0) << shipped << ": " << ok.err;
    EXPECT_EQ(ok.out.rfind("ok\n", 0), 0u) << shipped << ": " << ok.out;
  }
}

TEST(Calib, UsageErrorsExit2AndWriteNothing) {
  const std::string B = example_blob(), out = path("never_written");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "no input given"},
      {"--json-in " + kExample + " --blob-in " + B + " --blob-out " + out, "both --json-in and --blob-in"},
      {"--blob-in " + B + " --blob-out " + out, "--blob-out goes with --json-in"},
      {"--json-in " + kExample + " --json-out " + out, "--json-out goes with --blob-in"},
      {"--json-in " + kExample + " --blob-out -", "the blob is binary"},
      {"--json-in /nonexistent/cal.json --blob-out " + out, "cannot open '/nonexistent/cal.json'"},
      {"--blob-in " + temp_dir() + " --json-out " + out, "Is a directory"},
      {"--json-in " + kExample + " --blob-out /nonexistent/dir/cal.bin",
       "cannot create '/nonexistent/dir/cal.bin'"},
      {"--json-in", "--json-in"},  // CLI11: the option needs a file name
  };
  // A dangling symbolic link as the output: refused, the link left as it was.
  const std::string link = path("dangling_link");
  std::filesystem::remove(link);
  std::filesystem::create_symlink(path("no_such_target"), link);
  const RunResult d = calib("--json-in " + kExample + " --blob-out " + link);
  EXPECT_EQ(d.exit_code, 2) << d.err;
  EXPECT_NE(d.err.find("dangling link"), std::string::npos) << d.err;
  EXPECT_TRUE(std::filesystem::is_symlink(link));
  EXPECT_FALSE(std::filesystem::exists(path("no_such_target")));
  std::filesystem::remove(link);
  for (const auto& [args, says] : cases) {
    const RunResult r = calib(args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << args << ": " << r.err;
    EXPECT_EQ(r.out, "") << args;
    EXPECT_FALSE(std::filesystem::exists(out)) << args;
  }
  EXPECT_EQ(temp_files_left(), 0u);
}

TEST(Calib, HelpListsTheOptionsAndTheExitStatuses) {
  const RunResult r = calib("--help");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* s : {"--json-in", "--blob-in", "--json-out", "--blob-out", "Exit status: 0",
                        "3 the input is refused", "2 usage"})
    EXPECT_NE(r.out.find(s), std::string::npos) << s << " not in\n" << r.out;
  const RunResult top = run(kSim + " --help");
  EXPECT_NE(top.out.find("calib"), std::string::npos) << top.out;
}
