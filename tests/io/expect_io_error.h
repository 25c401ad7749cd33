#pragma once
// EXPECT_IO_ERROR(statement, fragments...): the statement must throw scanpaint::IoError whose message
// contains every fragment (typically the file name, "line 3" or "byte 84", and the problem).

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <initializer_list>
#include <string_view>

#include "core/errors.h"

namespace scanpaint::test {

inline void expect_message_contains(const IoError& error, std::initializer_list<std::string_view> fragments) {
  for (std::string_view fragment : fragments) EXPECT_THAT(error.what(), ::testing::HasSubstr(std::string(fragment)));
}

}  // namespace scanpaint::test

#define EXPECT_IO_ERROR(statement, ...)                                      \
  EXPECT_THROW(                                                              \
      {                                                                      \
        try {                                                                \
          statement;                                                         \
        } catch (const ::scanpaint::IoError& io_error) {                     \
          ::scanpaint::test::expect_message_contains(io_error, {__VA_ARGS__}); \
          throw;                                                             \
        }                                                                    \
      },                                                                     \
      ::scanpaint::IoError)
