#include "spray/dashboard/access.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace spray::dashboard {
namespace {

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '\n'))
    s.remove_suffix(1);
  return s;
}

}  // namespace

std::string load_token_file(const std::string& path) {
  // Open first, then fstat the open file: no window between the mode check and the read.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0)
    throw std::runtime_error(fmt::format("--token-file {}: {}", path, std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::runtime_error(fmt::format("--token-file {}: {}", path, std::strerror(e)));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(fmt::format("--token-file {}: not a regular file", path));
  }
  if ((st.st_mode & (S_IRWXG | S_IRWXO)) != 0) {
    ::close(fd);
    throw std::runtime_error(fmt::format(
        "--token-file {}: mode {:04o} lets group or other read it; refusing to enable commands "
        "(chmod 600 it, owned by root or the service user, or hand it over with systemd's "
        "LoadCredential=)",
        path, st.st_mode & 07777));
  }
  std::string content(4096, '\0');
  const ssize_t n = ::read(fd, content.data(), content.size());
  ::close(fd);
  if (n < 0) throw std::runtime_error(fmt::format("--token-file {}: cannot read", path));
  content.resize(static_cast<std::size_t>(n));
  std::string_view first(content);
  if (auto nl = first.find('\n'); nl != std::string_view::npos) first = first.substr(0, nl);
  first = trim(first);
  if (first.size() < 16)
    throw std::runtime_error(fmt::format(
        "--token-file {}: the token (first line) must have at least 16 characters, has {}", path,
        first.size()));
  for (char c : first)
    if (c <= ' ' || c > '~')
      throw std::runtime_error(fmt::format(
          "--token-file {}: the token must be printable ASCII without spaces", path));
  return std::string(first);
}

bool bearer_matches(std::string_view header, std::string_view token) noexcept {
  constexpr std::string_view scheme = "bearer ";
  if (token.empty() || header.size() < scheme.size()) return false;
  for (std::size_t i = 0; i < scheme.size(); ++i) {
    const char c = header[i] >= 'A' && header[i] <= 'Z' ? static_cast<char>(header[i] + 32) : header[i];
    if (c != scheme[i]) return false;
  }
  std::string_view given = header.substr(scheme.size());
  while (!given.empty() && given.front() == ' ') given.remove_prefix(1);
  while (!given.empty() && given.back() == ' ') given.remove_suffix(1);
  // Constant time in the token's content: every byte of the longer string is looked at.
  unsigned diff = given.size() == token.size() ? 0u : 1u;
  const std::size_t n = given.size() > token.size() ? given.size() : token.size();
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned a = i < given.size() ? static_cast<unsigned char>(given[i]) : 0u;
    const unsigned b = i < token.size() ? static_cast<unsigned char>(token[i]) : 0u;
    diff |= a ^ b;
  }
  return diff == 0;
}

bool ListenAddress::loopback() const {
  in_addr a4{};
  if (inet_pton(AF_INET, host.c_str(), &a4) == 1) return (ntohl(a4.s_addr) >> 24) == 127;
  in6_addr a6{};
  if (inet_pton(AF_INET6, host.c_str(), &a6) == 1) return IN6_IS_ADDR_LOOPBACK(&a6);
  return false;
}

ListenAddress parse_listen_address(std::string_view text) {
  ListenAddress a;
  std::string_view host, port;
  if (text.starts_with('[')) {
    const auto close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':')
      throw std::invalid_argument(fmt::format("--listen '{}': expected [IPv6]:PORT", text));
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else {
    const auto colon = text.rfind(':');
    if (colon == std::string_view::npos || text.find(':') != colon)
      throw std::invalid_argument(fmt::format(
          "--listen '{}': expected ADDR:PORT, e.g. 127.0.0.1:8080 or [::1]:8080", text));
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
  }
  a.host = std::string(host);
  in_addr a4{};
  in6_addr a6{};
  if (inet_pton(AF_INET, a.host.c_str(), &a4) != 1 && inet_pton(AF_INET6, a.host.c_str(), &a6) != 1)
    throw std::invalid_argument(fmt::format(
        "--listen '{}': '{}' is not a numeric IPv4 or IPv6 address", text, host));
  unsigned p = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), p);
  if (port.empty() || ec != std::errc{} || end != port.data() + port.size() || p == 0 || p > 65535)
    throw std::invalid_argument(fmt::format("--listen '{}': port must be 1-65535", text));
  a.port = static_cast<uint16_t>(p);
  return a;
}

}  // namespace spray::dashboard
