// Selftest helper: a dynamically linked C++ program (libstdc++) that sends one
// CAN frame on a SocketCAN interface and receives it on a second socket.
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <iostream>
#include <sstream>
#include <string>

static int open_can(const std::string& ifname) {
    int s = socket(PF_CAN, SOCK_RAW, CAN_RAW);
    if (s < 0) return -1;
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = static_cast<int>(if_nametoindex(ifname.c_str()));
    if (addr.can_ifindex == 0 || bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
        close(s);
        return -1;
    }
    timeval tv{2, 0};
    setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    return s;
}

int main(int argc, char** argv) {
    const std::string ifname = argc > 1 ? argv[1] : "vcan0";
    const int tx = open_can(ifname), rx = open_can(ifname);
    if (tx < 0 || rx < 0) { std::cerr << "cannot open " << ifname << "\n"; return 1; }
    can_frame f{};
    f.can_id = 0x1A5;
    f.can_dlc = 8;
    for (int i = 0; i < 8; ++i) f.data[i] = static_cast<unsigned char>(0x11 * (i + 1));
    if (write(tx, &f, sizeof f) != static_cast<ssize_t>(sizeof f)) { std::perror("write"); return 1; }
    can_frame g{};
    if (read(rx, &g, sizeof g) != static_cast<ssize_t>(sizeof g)) { std::perror("read"); return 1; }
    if (g.can_id != f.can_id || g.can_dlc != f.can_dlc || std::memcmp(g.data, f.data, 8) != 0) {
        std::cerr << "frame mismatch\n";
        return 1;
    }
    std::ostringstream os;
    os << "sent and received 0x" << std::hex << g.can_id << " [8] on " << ifname;
    std::cout << os.str() << "\n";
    return 0;
}
