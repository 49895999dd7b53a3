#pragma once
// The message of the exception of type E that f() throws, or a marker that
// matches no expected text when it throws nothing.
#include <string>

template <class E, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "<no exception thrown>";
}
