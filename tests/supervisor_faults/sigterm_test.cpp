#include <gtest/gtest.h>
TEST(Sigterm, Placeholder) { SUCCEED(); }
