// The HAL TelemetrySink contract on the control thread: publish(), publishStatus() and pollCommand() never
// allocate, also while the publisher thread and Fast DDS run. This binary replaces the global operator new and
// counts the calls made on the thread under test only (the DDS threads allocate as they please).

#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "dds_test_support.hpp"
#include "funnelfc/dds/dds_publisher.hpp"
#include "funnelfc/dds/ground_link.hpp"

namespace {

thread_local bool t_counting = false;
std::atomic<std::uint64_t> g_allocations{0};

void* allocate(std::size_t size, std::size_t alignment = alignof(std::max_align_t)) {
  if (t_counting) {
    g_allocations.fetch_add(1, std::memory_order_relaxed);
  }
  void* p = nullptr;
  if (alignment <= alignof(std::max_align_t)) {
    p = std::malloc(size == 0 ? 1 : size);
  } else if (posix_memalign(&p, alignment, size == 0 ? alignment : size) != 0) {
    p = nullptr;
  }
  return p;
}

}  // namespace

void* operator new(std::size_t size) {
  if (void* p = allocate(size)) {
    return p;
  }
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, std::align_val_t a) {
  if (void* p = allocate(size, static_cast<std::size_t>(a))) {
    return p;
  }
  throw std::bad_alloc();
}
void* operator new[](std::size_t size, std::align_val_t a) { return operator new(size, a); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept { return allocate(size); }
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept { return allocate(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace funnelfc::dds {
namespace {

using test::dds::syntheticSnapshot;

TEST(DdsPublisherAllocation, TheControlThreadCallsNeverAllocate) {
  constexpr std::uint32_t kPeriods = 5000;
  PublisherConfig c;
  c.domain_id = test::dds::testDomain();
  c.ns = test::dds::testNamespace();
  DdsPublisher pub(c);
  GroundConfig g;
  g.domain_id = c.domain_id;
  g.ns = c.ns;
  g.commands = true;
  GroundLink link(g);  // a matched reader: the publisher thread really writes while we count
  ASSERT_TRUE(test::dds::waitUntil([&] { return pub.telemetryReaders() > 0; }));
  CommandRequest arm;
  arm.sequence = 1;
  arm.kind = static_cast<std::uint32_t>(CommandKind::Arm);
  ASSERT_TRUE(link.waitForVehicle(test::dds::kWaitLimit));
  ASSERT_TRUE(link.sendCommand(arm));

  const hal::TelemetrySnapshot snapshot = syntheticSnapshot(3);
  sim::PlantTruth truth;
  truth.efficiency = {0.9F, 0.9F, 0.9F, 0.9F};
  StatusReport report = makeStatusReport(snapshot, false, 0, 0);
  std::uint32_t refused = 0;
  std::uint32_t polled = 0;
  Command command;
  t_counting = true;
  for (std::uint32_t i = 0; i < kPeriods; ++i) {
    refused += pub.publish(snapshot, truth) ? 0U : 1U;
    refused += pub.publish(snapshot) ? 0U : 1U;
    if (pub.pollCommand(command)) {
      ++polled;
      report.last_applied_sequence = command.sequence;
    }
    report.loop.periods = i;
    pub.publishStatus(report);
  }
  t_counting = false;

  EXPECT_EQ(g_allocations.load(), 0U);
  EXPECT_TRUE(test::dds::waitUntil([&] { return pub.telemetryPublished() + pub.telemetryDrops() == 2 * kPeriods; }));
  (void)refused;
  (void)polled;
}

}  // namespace
}  // namespace funnelfc::dds
