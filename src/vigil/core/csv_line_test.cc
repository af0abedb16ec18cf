#include "vigil/core/csv_line.h"

#include <gtest/gtest.h>

namespace vigil {
namespace {

using Cells = std::vector<std::string>;

TEST(CsvLine, SplitsTrimsAndKeepsEmptyCells) {
  EXPECT_EQ(split_csv_line("t_s,x_m"), (Cells{"t_s", "x_m"}));
  EXPECT_EQ(split_csv_line(" 1.5 , 2\r"), (Cells{"1.5", "2"}));
  EXPECT_EQ(split_csv_line("1,,3"), (Cells{"1", "", "3"}));
  EXPECT_EQ(split_csv_line("1,2,"), (Cells{"1", "2", ""}));
  EXPECT_EQ(split_csv_line(""), (Cells{""}));
}

}  // namespace
}  // namespace vigil
