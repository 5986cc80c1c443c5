#pragma once
// Who may command the rig, and where the dashboard listens. Start-up time only (allocates,
// throws), apart from bearer_matches, which runs per request.
#include <cstdint>
#include <string>
#include <string_view>

namespace spray::dashboard {

// Reads the bearer token from `path`: the first line, surrounding whitespace trimmed. Throws
// std::runtime_error with a clear message when the file cannot be read, is not a regular file,
// is readable or writable by group or other ("... mode 0644: chmod 600 it, or let systemd's
// LoadCredential= hand it over"), or holds fewer than 16 characters.
std::string load_token_file(const std::string& path);

// The request's Authorization header carries "Bearer <token>" (case-insensitive scheme).
// Compares in time independent of where the strings differ.
bool bearer_matches(std::string_view authorization_header, std::string_view token) noexcept;

struct ListenAddress {
  std::string host;  // numeric IPv4 or IPv6 (no brackets)
  uint16_t port = 0;
  bool loopback() const;
};

// "127.0.0.1:8080", "[::1]:8080", "0.0.0.0:80". Throws std::invalid_argument naming what is
// wrong. Host names are refused: the address the operator configures is the one bound.
ListenAddress parse_listen_address(std::string_view text);

}  // namespace spray::dashboard
