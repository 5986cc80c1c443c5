// Line-oriented front end of the C++ DBC codec, driven by cross_check.py (canmatrix on the
// other side). Usage: dbc_codec_tool FILE.dbc, then on stdin, one request per line:
//   E <message> <signal>=<physical> ...   ->  OK <hex data>          (encode)
//   D <message> <hex data>                ->  OK <signal>=<physical> ...  (decode; signals of
//                                             other multiplexer groups are left out)
// Anything wrong gives "ERR <reason>" for that line.
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "spray/can/dbc_parser.hpp"
#include "spray/can/signal_codec.hpp"

namespace {

using namespace spray::can;

struct MessageCodec {
  MessageRef message;
  std::vector<std::pair<std::string, SignalRef>> signals;
};

std::string hex(const CanFrame& f) {
  std::string s;
  char b[3];
  for (unsigned i = 0; i < f.dlc; ++i) {
    std::snprintf(b, sizeof b, "%02X", f.data[i]);
    s += b;
  }
  return s;
}

bool parse_hex(const std::string& h, CanFrame& f) {
  if (h.size() % 2 != 0 || h.size() > 16) return false;
  f.dlc = static_cast<uint8_t>(h.size() / 2);
  for (unsigned i = 0; i < f.dlc; ++i) {
    char* end = nullptr;
    const std::string byte = h.substr(2 * i, 2);
    f.data[i] = static_cast<uint8_t>(std::strtoul(byte.c_str(), &end, 16));
    if (*end != '\0') return false;
  }
  return true;
}

std::string run(const std::map<std::string, MessageCodec>& codecs, const std::string& line) {
  std::istringstream in(line);
  std::string op, name;
  in >> op >> name;
  const auto it = codecs.find(name);
  if (it == codecs.end()) return "ERR unknown message " + name;
  const MessageCodec& mc = it->second;
  if (op == "E") {
    CanFrame f = mc.message.make_frame();
    std::string kv;
    while (in >> kv) {
      const auto eq = kv.find('=');
      if (eq == std::string::npos) return "ERR bad pair " + kv;
      const std::string sig = kv.substr(0, eq);
      const SignalRef* ref = nullptr;
      for (const auto& [n, r] : mc.signals) {
        if (n == sig) ref = &r;
      }
      if (ref == nullptr) return "ERR unknown signal " + sig;
      const CodecStatus st = encode(*ref, std::strtod(kv.c_str() + eq + 1, nullptr), f);
      if (st != CodecStatus::Ok && st != CodecStatus::Clamped) return std::string("ERR ") + to_string(st);
    }
    return "OK " + hex(f);
  }
  if (op == "D") {
    std::string h;
    in >> h;
    CanFrame f;
    if (!parse_hex(h, f)) return "ERR bad hex " + h;
    std::string out = "OK";
    char buf[64];
    for (const auto& [n, r] : mc.signals) {
      const Decoded d = decode(r, f);
      if (d.status == CodecStatus::MuxMismatch) continue;
      if (d.status != CodecStatus::Ok) return "ERR " + n + " " + to_string(d.status);
      std::snprintf(buf, sizeof buf, "%.17g", d.value);
      out += " " + n + "=" + buf;
    }
    return out;
  }
  return "ERR unknown op " + op;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: dbc_codec_tool FILE.dbc < requests\n";
    return 2;
  }
  try {
    const DbcDatabase db = load_dbc_file(argv[1]);
    std::map<std::string, MessageCodec> codecs;
    for (const auto& m : db.messages) {
      MessageCodec mc;
      mc.message = resolve_message(m);
      for (const auto& s : m.signals) mc.signals.emplace_back(s.name, resolve_signal(m, s.name));
      codecs.emplace(m.name, std::move(mc));
    }
    std::string line;
    while (std::getline(std::cin, line)) std::cout << run(codecs, line) << '\n';
  } catch (const std::exception& e) {
    std::cerr << "dbc_codec_tool: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
