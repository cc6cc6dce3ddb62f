// mwd-can-command: prints one MWD_Command frame in cansend form (ID#DATA), for the VM tests.
//   mwd-can-command NODE COUNTER CODE [PARAM...] [--bad-crc] [--dlc N]
// CODE: the command code (messages.hpp CommandCode, e.g. 8 = SET_MODE); PARAMs: the command's
// physical parameters in table order. --bad-crc flips the CRC byte; --dlc N truncates the frame.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "mwd/fw/can/command.hpp"

int main(int argc, char** argv) {
  namespace can = mwd::fw::can;
  if (argc < 4) {
    std::fprintf(stderr, "usage: mwd-can-command NODE COUNTER CODE [PARAM...] [--bad-crc] [--dlc N]\n");
    return 2;
  }
  const auto node = static_cast<std::uint8_t>(std::atoi(argv[1]));
  const auto counter = static_cast<std::uint8_t>(std::atoi(argv[2]));
  const auto code = static_cast<can::CommandCode>(std::atoi(argv[3]));
  double params[8] = {};
  std::size_t np = 0;
  bool bad_crc = false;
  int dlc = -1;
  for (int i = 4; i < argc; ++i) {
    if (std::strcmp(argv[i], "--bad-crc") == 0) bad_crc = true;
    else if (std::strcmp(argv[i], "--dlc") == 0 && i + 1 < argc) dlc = std::atoi(argv[++i]);
    else if (np < 8) params[np++] = std::atof(argv[i]);
  }
  can::Frame f = can::make_command(node, counter, code, params, np);
  if (bad_crc) f.data[0] = static_cast<std::uint8_t>(f.data[0] ^ 0xFFu);
  if (dlc >= 0 && dlc <= 8) f.dlc = static_cast<std::uint8_t>(dlc);
  std::printf("%08X#", f.id);
  for (std::size_t i = 0; i < f.dlc; ++i) std::printf("%02X", f.data[i]);
  std::printf("\n");
  return 0;
}
