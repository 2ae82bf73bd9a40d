#include <gtest/gtest.h>
TEST(LocalizerMrpt, Placeholder) { GTEST_SKIP() << "written next"; }
