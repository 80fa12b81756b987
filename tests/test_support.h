// Shared by the GPU tests: one Vulkan context with the Khronos validation
// layer required (a missing layer fails the test) and a fixture that fails
// any test during which the layer reported an error.
#pragma once
#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <vector>

#include "vk/context.h"

namespace im::test {

// The process-wide context, created on first use with Validation::Required.
vk::Context& ctx();

class VkTest : public ::testing::Test {
 protected:
  void SetUp() override { errors_before_ = ctx().validation_errors(); }
  void TearDown() override {
    EXPECT_TRUE(ctx().validation_enabled());
    EXPECT_EQ(ctx().validation_errors(), errors_before_)
        << "Vulkan validation error(s) during this test; last: " << ctx().last_validation_error();
  }
  int errors_before_ = 0;
};

// Deterministic RGBA8 noise (alpha random too: it must be ignored).
inline std::vector<uint8_t> random_rgba(size_t pixels, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint8_t> v(pixels * 4);
  for (auto& b : v) b = uint8_t(rng() >> 24);
  return v;
}

}  // namespace im::test
