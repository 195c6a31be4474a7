#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "transport/curve_auth.hpp"

namespace powderdem::server {
namespace {

namespace fs = std::filesystem;

constexpr const char* kKey = "rq:rM>}U?@Lns47E1%kR.o@n%FcmmsL/@{H8]yf7";

TEST(CurveAuth, KeyLines) {
  EXPECT_EQ(key_in_line(kKey), kKey);
  EXPECT_EQ(key_in_line(std::string("  ") + kKey + "  # alice\r"), kKey);
  EXPECT_EQ(key_in_line(""), std::nullopt);
  EXPECT_EQ(key_in_line("   "), std::nullopt);
  EXPECT_EQ(key_in_line("# the lab's workstations"), std::nullopt);
  // '#' is a Z85 digit: a key may begin with it.
  const std::string hash_key = std::string("#") + (kKey + 1);
  EXPECT_EQ(key_in_line(hash_key), hash_key);
  EXPECT_THROW(key_in_line("not a key"), std::runtime_error);
  EXPECT_THROW(key_in_line(std::string(kKey) + "x"), std::runtime_error);
}

TEST(CurveAuth, KeygenWritesAPairTheServerReads) {
  const fs::path dir = fs::temp_directory_path() / ("powderdem-keys-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string prefix = (dir / "server").string();
  write_keypair(prefix);
  EXPECT_THROW(write_keypair(prefix), std::runtime_error);  // never overwrites
  const std::string secret = read_key_file(prefix + ".secret");
  const std::string public_key = read_key_file(prefix + ".public");
  EXPECT_EQ(curve_public_key_of(secret), public_key);
  EXPECT_EQ(fs::status(prefix + ".secret").permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write);

  std::ofstream(dir / "allowed") << "# clients\n" << public_key << " # self\n\n" << kKey << "\n";
  EXPECT_EQ(read_allow_list(dir / "allowed"), (std::vector<std::string>{public_key, kKey}));
  std::ofstream(dir / "two") << public_key << "\n" << kKey << "\n";
  EXPECT_THROW(read_key_file(dir / "two"), std::runtime_error);  // one key per key file
  std::ofstream(dir / "broken") << "hello\n";
  EXPECT_THROW(read_allow_list(dir / "broken"), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace powderdem::server
