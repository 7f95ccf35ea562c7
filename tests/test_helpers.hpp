#pragma once
// Small builders shared by the tests.
#include <gtest/gtest.h>

#include <string>

#include "turboadmm/turboadmm.hpp"

namespace turboadmm::test {

// Expects `fn` to throw InvalidInputError whose field is `field` and whose message contains `text`.
template <class Fn>
void expect_invalid(Fn&& fn, const std::string& field, const std::string& text) {
  try {
    fn();
    ADD_FAILURE() << "expected InvalidInputError on " << field;
  } catch (const InvalidInputError& e) {
    EXPECT_EQ(e.field(), field) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

}  // namespace turboadmm::test
