#include "pto/io/read_file.h"

#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

namespace pto::io {
namespace {

std::filesystem::path tempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("pto_read_file_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
          "_" + name);
}

TEST(ReadWholeFile, ReturnsEveryByteIncludingNulAndNoTrailingNewline) {
  const std::filesystem::path path = tempPath("bytes");
  const std::string bytes("a\0b\r\nc", 6);
  std::ofstream(path, std::ios::binary) << bytes;
  EXPECT_EQ(readWholeFile(path), bytes);
  std::filesystem::remove(path);
}

TEST(ReadWholeFile, EmptyFileIsEmptyNotMissing) {
  const std::filesystem::path path = tempPath("empty");
  std::ofstream(path, std::ios::binary).close();
  EXPECT_EQ(readWholeFile(path), std::string());
  std::filesystem::remove(path);
}

TEST(ReadWholeFile, MissingFileAndDirectoryAreNullopt) {
  EXPECT_EQ(readWholeFile("/nonexistent/pto/file.json"), std::nullopt);
  EXPECT_EQ(readWholeFile(std::filesystem::temp_directory_path()), std::nullopt);
}

}  // namespace
}  // namespace pto::io
