// Resident host memory (hal/host/resident.hpp) and what it is for: the recorder's ring is in place before the
// run, so the task's thread publishes a ring's worth of rows without taking a page fault.
#include "funnelfc/hal/host/resident.hpp"

#include <gtest/gtest.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "funnelfc/sim/recorder.hpp"

namespace funnelfc {
namespace {

std::size_t pageSize() { return static_cast<std::size_t>(::sysconf(_SC_PAGESIZE)); }

/// Pages of [data, data + bytes) that are in memory now (mincore).
std::size_t residentPages(const void* data, std::size_t bytes) {
  const std::size_t pages = (bytes + pageSize() - 1) / pageSize();
  std::vector<unsigned char> in_core(pages);
  if (::mincore(const_cast<void*>(data), bytes, in_core.data()) != 0) {
    return 0;
  }
  return static_cast<std::size_t>(
      std::count_if(in_core.begin(), in_core.end(), [](unsigned char c) { return (c & 1U) != 0; }));
}

/// Minor page faults taken by the calling thread so far.
long threadMinorFaults() {
  rusage usage{};
  ::getrusage(RUSAGE_THREAD, &usage);
  return usage.ru_minflt;
}

/// A sanitizer maps its shadow memory lazily: the first access to a page of a fresh mapping faults in the
/// page's shadow, whatever the mapping itself does. The fault counts below then measure the sanitizer.
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
constexpr bool kShadowMemory = true;
#else
constexpr bool kShadowMemory = false;
#endif
#else
constexpr bool kShadowMemory = false;
#endif
#define SKIP_UNDER_SHADOW_MEMORY() \
  if (kShadowMemory) GTEST_SKIP() << "page faults of the sanitizer's shadow memory, not of the mapping"

TEST(ResidentRegion, EveryPageIsInMemoryBeforeItIsTouchedAndReadsZero) {
  SKIP_UNDER_SHADOW_MEMORY();
  constexpr std::size_t kBytes = std::size_t{3} << 20;
  const hal::host::ResidentRegion region(kBytes);
  ASSERT_NE(region.data(), nullptr);
  EXPECT_EQ(region.size(), kBytes);
  EXPECT_EQ(residentPages(region.data(), kBytes), kBytes / pageSize());
  const long before = threadMinorFaults();
  std::uint64_t sum = 0;
  for (std::size_t i = 0; i < kBytes; i += 64) {
    sum += static_cast<unsigned char>(region.bytes()[i]);
    region.bytes()[i] = 1;
  }
  EXPECT_EQ(sum, 0U);
  EXPECT_LT(threadMinorFaults() - before, 8);  // 768 pages written: none faulted in one by one
}

TEST(ResidentRegion, ZeroBytesMapNothingAndAMoveHandsTheMappingOver) {
  const hal::host::ResidentRegion none(0);
  EXPECT_EQ(none.data(), nullptr);
  EXPECT_EQ(none.size(), 0U);

  hal::host::ResidentRegion first(pageSize());
  void* const mapping = first.data();
  hal::host::ResidentRegion second(std::move(first));
  EXPECT_EQ(second.data(), mapping);
  EXPECT_EQ(second.size(), pageSize());
  EXPECT_EQ(first.data(), nullptr);  // NOLINT(bugprone-use-after-move): the moved-from state is the point
  EXPECT_EQ(first.size(), 0U);
}

struct Counted {
  static inline int alive = 0;
  explicit Counted(int v) : value(v) { ++alive; }
  ~Counted() { --alive; }
  Counted(const Counted&) = delete;
  Counted& operator=(const Counted&) = delete;
  int value;
  std::array<char, 100000> payload{};
};

TEST(Resident, ConstructsItsObjectWithTheArgumentsInResidentMemoryAndDestroysIt) {
  {
    const hal::host::Resident<Counted> box(42);
    EXPECT_EQ(Counted::alive, 1);
    EXPECT_EQ(box->value, 42);
    EXPECT_EQ((*box).payload[99999], 0);
    EXPECT_EQ(residentPages(&*box, sizeof(Counted)), (sizeof(Counted) + pageSize() - 1) / pageSize());
  }
  EXPECT_EQ(Counted::alive, 0);
}

TEST(RunRecorderMemory, TheTasksThreadPublishesARingOfRowsWithoutPageFaults) {
  SKIP_UNDER_SHADOW_MEMORY();
  // GIVEN a recorder writing into a fresh folder (the ring is 0.75 MB: 185 pages faulted in on first use
  // before it was resident)
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "funnelfc_resident_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  sim::RunRecorder recorder(dir, false);
  hal::TelemetrySnapshot snapshot{};

  // WHEN this thread publishes as many rows as the ring holds
  const long before = threadMinorFaults();
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < sim::RunRecorder::kQueueCapacity; ++i) {
    snapshot.step = static_cast<std::uint32_t>(i);
    accepted += recorder.publish(snapshot, funnelfc::sim::PlantTruth{}) ? 1U : 0U;
  }
  const long faults = threadMinorFaults() - before;

  // THEN every row was taken, and the thread took (almost) no page faults doing so
  EXPECT_EQ(accepted, sim::RunRecorder::kQueueCapacity);
  EXPECT_LT(faults, 8);
  EXPECT_TRUE(recorder.close());
  EXPECT_EQ(recorder.rows(), sim::RunRecorder::kQueueCapacity);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace funnelfc
