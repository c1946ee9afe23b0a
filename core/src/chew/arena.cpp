// Lazily faulted zero memory for the shared arrays of chew/arena.hpp.
#include "chew/arena.hpp"

#include <cstdlib>
#include <new>

#if defined(__unix__) || defined(__APPLE__)
#include <sys/mman.h>
#define BLCORE_HAVE_MMAP 1
#endif

namespace blcore::detail::chew {

// An anonymous private mapping is zero-filled by the kernel on first touch
// and costs nothing before; calloc promises the zeros but may write them
// (memory it reuses from the heap), touching the slack the arrays reserve.
void* lazy_zeroed_bytes(size_t bytes) {
  if (bytes == 0) return nullptr;
#ifdef BLCORE_HAVE_MMAP
  void* p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE,
                 MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE, -1, 0);
  if (p == MAP_FAILED) throw std::bad_alloc();
  return p;
#else
  void* p = std::calloc(bytes, 1);
  if (p == nullptr) throw std::bad_alloc();
  return p;
#endif
}

void free_lazy_zeroed_bytes(void* p, size_t bytes) noexcept {
  if (p == nullptr) return;
#ifdef BLCORE_HAVE_MMAP
  munmap(p, bytes);
#else
  (void)bytes;
  std::free(p);
#endif
}

}  // namespace blcore::detail::chew
