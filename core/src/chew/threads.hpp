// Two pieces of work at once, when a core is spare: what the
// divide-and-conquer engine runs in parallel (the two halves of the top
// levels of its recursion, the two halves of its export).
#pragma once

#include <algorithm>
#include <atomic>
#include <exception>
#include <memory>
#include <system_error>
#include <thread>
#include <tuple>
#include <type_traits>

namespace blcore::detail::chew {

/// Threads that all calls together may start beyond their callers' own.
inline std::atomic<int>& spare_threads() {
  static std::atomic<int> spare{std::max(1, static_cast<int>(std::thread::hardware_concurrency())) -
                                1};
  return spare;
}

/// Runs `first` on a spare thread if there is one and the work is
/// `worth_a_thread` (else before `second`) and `second` on this one;
/// returns when both are done. An exception of
/// either is rethrown here, `first`'s if both threw. The two must not touch
/// the same mutable state.
template <class First, class Second>
void run_both(First&& first, Second&& second, bool worth_a_thread = true) {
  if (!worth_a_thread) {
    first();
    second();
    return;
  }
  std::exception_ptr failure;
  const auto guarded = [&] {
    try {
      first();
    } catch (...) { failure = std::current_exception(); }
  };
  int n = spare_threads().load();
  while (n > 0 && !spare_threads().compare_exchange_weak(n, n - 1)) {}
  {
    std::jthread worker;  // joined before this scope is left, also by an exception of second
    if (n > 0) {
      worker = std::jthread([&] {
        guarded();
        spare_threads().fetch_add(1);
      });
    } else {
      guarded();
    }
    second();
  }
  if (failure) std::rethrow_exception(failure);
}

/// Destroys `objects` (taken over) on a thread of their own, which the
/// caller does not wait for; on this thread if none can be started. For
/// what a call has finished with: freeing it is work the caller's result
/// does not need (unmapping the builder's arrays alone is thousands of
/// pages on a large input).
template <class... Objects>
void destroy_in_background(Objects&&... objects) {
  auto owned = std::make_shared<std::tuple<std::decay_t<Objects>...>>(std::move(objects)...);
  try {
    std::thread([owned]() mutable { owned.reset(); }).detach();
  } catch (const std::system_error&) {
    // owned is destroyed here, on this thread, with the last reference
  }
}

}  // namespace blcore::detail::chew
