#include "vigil/core/output_file.h"

#include "vigil/core/testing/shared_data.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace vigil {
namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_through(OutputFile& f, const std::string& text) { std::ofstream(f.temp_path()) << text; }

std::size_t files_in(const fs::path& dir) {
  return static_cast<std::size_t>(std::distance(fs::directory_iterator(dir), fs::directory_iterator()));
}

TEST(OutputFile, AppearsWhenDoneAndReplacesTheOldFile) {
  const fs::path dir = testing::temp_dir("output_file_done");
  const fs::path target = dir / "out.csv";
  std::ofstream(target) << "old";
  {
    OutputFile f(target.string());
    EXPECT_EQ(fs::path(f.temp_path()).parent_path(), dir) << "beside the target: the rename stays on one file system";
    write_through(f, "new");
    EXPECT_EQ(read_all(target), "old") << "the target is untouched while the writer writes";
  }
  EXPECT_EQ(read_all(target), "new");
  EXPECT_EQ(files_in(dir), 1u) << "no temporary left behind";
}

TEST(OutputFile, AnExceptionKeepsTheOldFile) {
  const fs::path dir = testing::temp_dir("output_file_throw");
  const fs::path target = dir / "out.log";
  std::ofstream(target) << "a good file";
  try {
    OutputFile f(target.string());
    write_through(f, "half of a");
    throw std::runtime_error("the run failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(read_all(target), "a good file");
  EXPECT_EQ(files_in(dir), 1u);
}

TEST(OutputFile, ADiscardedFileNeverAppears) {
  const fs::path dir = testing::temp_dir("output_file_discard");
  {
    OutputFile f((dir / "new.csv").string());
    write_through(f, "x");
    f.discard();
  }
  EXPECT_EQ(files_in(dir), 0u);
}

TEST(OutputFile, ACommitThatCannotRenameSaysWhy) {
  const fs::path dir = testing::temp_dir("output_file_rename");
  fs::create_directories(dir / "a_folder" / "inside");  // a non-empty folder cannot be renamed over
  OutputFile f((dir / "a_folder").string());
  write_through(f, "x");
  try {
    f.commit();
    FAIL() << "renamed over a non-empty folder";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("a_folder"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(f.temp_path()));
}

TEST(WriteTextFile, WritesAllOrNothingAndSaysWhy) {
  const fs::path dir = testing::temp_dir("write_text_file");
  const fs::path target = dir / "eval.json";
  std::ofstream(target) << "old";
  write_text_file(target.string(), "{\"rmse\": 1}\n");
  EXPECT_EQ(read_all(target), "{\"rmse\": 1}\n");
  EXPECT_EQ(files_in(dir), 1u);
  try {
    write_text_file((dir / "no_such_folder" / "x.json").string(), "x");
    FAIL() << "wrote into a folder that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("No such file or directory"), std::string::npos) << e.what();
  }
}

TEST(RefuseToOverwrite, SameFileByAnyName) {
  const fs::path dir = testing::temp_dir("refuse_overwrite");
  const fs::path in = dir / "match.log";
  std::ofstream(in) << "log";
  fs::create_symlink(in, dir / "link.log");
  fs::create_hard_link(in, dir / "hard.log");
  const std::string same[] = {in.string(), (dir / "." / "match.log").string(), (dir / "link.log").string(),
                              (dir / "hard.log").string()};
  for (const std::string& out : same) {
    try {
      refuse_to_overwrite({"", out}, {in.string()});
      ADD_FAILURE() << "accepted " << out;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("it is the input"), std::string::npos) << e.what();
    }
  }
  // Another file, a file not there yet and empty names are fine.
  std::ofstream(dir / "other.log") << "other";
  EXPECT_NO_THROW(refuse_to_overwrite({(dir / "other.log").string(), (dir / "new.log").string(), ""},
                                      {in.string(), ""}));
  EXPECT_EQ(read_all(in), "log");
}

}  // namespace
}  // namespace vigil
