// The radix heap behind the planner's open lists: pops in order of f, the
// newest first among equal f, for any monotone push sequence (checked
// against a sorted reference), across bucket redistributions, and after
// Clear().
#include <cstdint>
#include <random>
#include <vector>

#include "khep/planning/internal/radix_heap.hpp"

#include "cmocka_cpp.hpp"

namespace {

using khep::planning::internal::RadixHeap;

struct Entry {
  uint64_t f;
  uint32_t id;  // push order
};

// The entry a correct heap pops next from `open`: least f, then the
// highest id (the newest). Removes it from `open`.
Entry PopReference(std::vector<Entry>* open) {
  size_t best = 0;
  for (size_t k = 1; k < open->size(); ++k) {
    const Entry& a = (*open)[k];
    const Entry& b = (*open)[best];
    if (a.f < b.f || (a.f == b.f && a.id > b.id)) best = k;
  }
  const Entry e = (*open)[best];
  open->erase(open->begin() + static_cast<long>(best));
  return e;
}

// Pops the heap and the reference and checks that they agree; returns
// the popped key.
uint64_t CheckPop(RadixHeap<Entry>* h, std::vector<Entry>* open) {
  const Entry want = PopReference(open);
  assert_false(h->Empty());
  const Entry got = h->Pop();
  assert_int_equal(got.f, want.f);
  assert_int_equal(got.id, want.id);
  return got.f;
}

// Equal keys come out last in, first out.
void test_equal_keys_newest_first(void** state) {
  (void)state;
  RadixHeap<Entry> h;
  for (uint32_t id = 0; id < 5; ++id) h.Push({42, id});
  h.Push({7, 5});
  assert_int_equal(h.Pop().id, 5);
  for (uint32_t id = 5; id-- > 0;) {
    const Entry e = h.Pop();
    assert_int_equal(e.f, 42);
    assert_int_equal(e.id, id);
  }
  assert_true(h.Empty());
}

// Random monotone sequences, as A* makes them: every push is at or above
// the last pop, by small steps (most keys share high bits) or by large
// ones (keys spread over many buckets; 2000 steps of up to 2^50 stay
// below 2^61).
void test_matches_sorted_reference(void** state) {
  (void)state;
  std::mt19937_64 rng(16);
  RadixHeap<Entry> h;
  for (int run = 0; run < 40; ++run) {
    h.Clear();
    std::vector<Entry> open;
    const int shift = run % 2 ? 50 : 8;
    uint64_t last = 0;
    uint32_t id = 0;
    for (int step = 0; step < 2000; ++step) {
      if (open.empty() || rng() % 3 != 0) {
        const uint64_t f = last + (rng() >> (64 - shift)) / (1 + rng() % 4);
        h.Push({f, id});
        open.push_back({f, id});
        ++id;
      } else {
        last = CheckPop(&h, &open);
      }
    }
    while (!open.empty()) CheckPop(&h, &open);
    assert_true(h.Empty());
  }
}

// Clear() forgets the last key: a new query may start below the old one.
void test_clear_restarts_from_zero(void** state) {
  (void)state;
  RadixHeap<Entry> h;
  h.Push({1000, 0});
  h.Push({2000, 1});
  assert_int_equal(h.Pop().f, 1000);
  h.Clear();
  assert_true(h.Empty());
  h.Push({3, 2});
  h.Push({1, 3});
  assert_int_equal(h.Pop().f, 1);
  assert_int_equal(h.Pop().f, 3);
  assert_true(h.Empty());
}

}  // namespace

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_equal_keys_newest_first),
      cmocka_unit_test(test_matches_sorted_reference),
      cmocka_unit_test(test_clear_restarts_from_zero),
  };
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
