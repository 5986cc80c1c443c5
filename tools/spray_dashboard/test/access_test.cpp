#include "spray/dashboard/access.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace spray::dashboard {
namespace {

struct TempFile {
  std::string path;
  TempFile(const std::string& content, mode_t mode) {
    char tmpl[] = "/tmp/spray-dashboard-token-XXXXXX";
    const int fd = mkstemp(tmpl);
    path = tmpl;
    std::ofstream(path) << content;
    chmod(path.c_str(), mode);
    close(fd);
  }
  ~TempFile() { std::remove(path.c_str()); }
};

std::string error_of(const std::string& path) {
  try {
    load_token_file(path);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "(loaded)";
}

TEST(TokenFile, ReadsTheFirstLineOfAPrivateFile) {
  TempFile f("  s3cret-token-0123456789 \nsecond line\n", 0600);
  EXPECT_EQ(load_token_file(f.path), "s3cret-token-0123456789");
  TempFile r("s3cret-token-0123456789", 0400);
  EXPECT_EQ(load_token_file(r.path), "s3cret-token-0123456789");
}

TEST(TokenFile, RefusesAFileGroupOrOtherCanRead) {
  TempFile f("s3cret-token-0123456789\n", 0644);
  const std::string e = error_of(f.path);
  EXPECT_NE(e.find("mode 0644 lets group or other read it"), std::string::npos) << e;
  EXPECT_NE(e.find("refusing to enable commands"), std::string::npos) << e;
  TempFile g("s3cret-token-0123456789\n", 0640);
  EXPECT_NE(error_of(g.path).find("mode 0640"), std::string::npos);
}

TEST(TokenFile, RefusesMissingShortAndNonRegularFiles) {
  EXPECT_NE(error_of("/nonexistent/token").find("No such file"), std::string::npos);
  TempFile shortf("abc\n", 0600);
  EXPECT_NE(error_of(shortf.path).find("at least 16 characters, has 3"), std::string::npos);
  TempFile spaced("abc def ghi jkl mno\n", 0600);
  EXPECT_NE(error_of(spaced.path).find("printable ASCII without spaces"), std::string::npos);
  EXPECT_NE(error_of("/tmp").find("not a regular file"), std::string::npos);
}

TEST(Bearer, MatchesOnlyTheExactToken) {
  const std::string token = "s3cret-token-0123456789";
  EXPECT_TRUE(bearer_matches("Bearer s3cret-token-0123456789", token));
  EXPECT_TRUE(bearer_matches("bearer  s3cret-token-0123456789 ", token));
  EXPECT_FALSE(bearer_matches("", token));
  EXPECT_FALSE(bearer_matches("Bearer", token));
  EXPECT_FALSE(bearer_matches("Bearer s3cret-token-012345678", token));
  EXPECT_FALSE(bearer_matches("Bearer s3cret-token-01234567890", token));
  EXPECT_FALSE(bearer_matches("Basic s3cret-token-0123456789", token));
  EXPECT_FALSE(bearer_matches("Bearer ", ""));
}

TEST(ListenAddress, ParsesNumericAddressesAndKnowsLoopback) {
  auto a = parse_listen_address("127.0.0.1:8080");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 8080);
  EXPECT_TRUE(a.loopback());
  a = parse_listen_address("[::1]:9000");
  EXPECT_EQ(a.host, "::1");
  EXPECT_TRUE(a.loopback());
  a = parse_listen_address("0.0.0.0:80");
  EXPECT_FALSE(a.loopback());
  EXPECT_FALSE(parse_listen_address("192.168.1.20:8080").loopback());
}

TEST(ListenAddress, RefusesNamesAndBadPorts) {
  EXPECT_THROW(parse_listen_address("localhost:8080"), std::invalid_argument);
  EXPECT_THROW(parse_listen_address("127.0.0.1"), std::invalid_argument);
  EXPECT_THROW(parse_listen_address("127.0.0.1:0"), std::invalid_argument);
  EXPECT_THROW(parse_listen_address("127.0.0.1:65536"), std::invalid_argument);
  EXPECT_THROW(parse_listen_address("127.0.0.1:80x"), std::invalid_argument);
  EXPECT_THROW(parse_listen_address("::1:8080"), std::invalid_argument);
  EXPECT_THROW(parse_listen_address("[::1]8080"), std::invalid_argument);
}

}  // namespace
}  // namespace spray::dashboard
