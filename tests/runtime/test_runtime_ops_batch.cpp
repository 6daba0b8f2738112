// Runtime: Instance::apply, many splits and collapses as one net change. Checked against
// the same operations made one by one on a twin instance (return value, cut, front,
// counters, LOD position, per-face buffer contents) and against a from-scratch extraction
// of the cut, with the refresh() ranges keeping a GPU-side copy exact; and selection with
// fold-over checks between batches.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "runtime_test_support.h"

namespace semisimp::test {
namespace {

struct Twins {
  std::unique_ptr<rt::Instance> batch, single;
  Shadow shadow;
};

Twins make_twins(const Built& b, uint32_t position) {
  Twins t;
  EXPECT_TRUE(rt::Instance::create(b.rh, &t.batch).ok());
  EXPECT_TRUE(rt::Instance::create(b.rh, &t.single).ok());
  t.batch->set_lod_position(position);
  t.single->set_lod_position(position);
  return t;
}

// Applies the lists to both twins and compares everything the API shows.
void apply_both(const Built& b, Twins& t, const std::vector<uint32_t>& splits, const std::vector<uint32_t>& collapses,
                const std::string& what) {
  uint32_t want = 0;
  for (uint32_t n : splits) want += t.single->split(rt::NodeId(n));
  for (uint32_t n : collapses) want += t.single->collapse(rt::NodeId(n));
  EXPECT_EQ(t.batch->apply(splits, collapses), want) << what;
  EXPECT_TRUE(std::equal(t.batch->applied().begin(), t.batch->applied().end(), t.single->applied().begin(),
                         t.single->applied().end()))
      << what;
  std::set<uint32_t> fa(t.batch->front().begin(), t.batch->front().end()),
      fb(t.single->front().begin(), t.single->front().end());
  EXPECT_EQ(fa, fb) << what;
  EXPECT_EQ(fa.size(), t.batch->front().size()) << what;
  EXPECT_EQ(t.batch->counters().splits, t.single->counters().splits) << what;
  EXPECT_EQ(t.batch->counters().collapses, t.single->counters().collapses) << what;
  EXPECT_EQ(t.batch->lod_position(), t.single->lod_position()) << what;
  EXPECT_EQ(t.batch->face_count(), t.single->face_count()) << what;
  EXPECT_EQ(t.batch->vertex_count(), t.single->vertex_count()) << what;
  EXPECT_TRUE(faces_of(*t.batch) == faces_of(*t.single)) << what;
  EXPECT_EQ(check_instance(b, *t.batch), 0) << what;
  EXPECT_TRUE(t.shadow.update(*t.batch)) << what;
}

// Random lists: splits of front nodes in descending id order (parents first, so chains of
// splits happen), collapses of random interior nodes in ascending order (children first:
// chains of collapses), plus illegal entries (leaves, out of range, repeats) and nodes
// split and collapsed again in the same batch.
void random_batches(const Built& b, uint32_t rounds, uint32_t seed, bool tables_first) {
  std::mt19937 rng(seed);
  const uint32_t I = b.rh->interior_count(), L = b.rh->leaf_count(), N = b.rh->node_count();
  Twins t = make_twins(b, I / 2);
  const auto children = b.rh->children();
  uint32_t big_net = 0;
  for (uint32_t r = 0; r < rounds; ++r) {
    if (tables_first && r % 4 == 0) {  // a slider position first: the batch leaves the slider layout
      const uint32_t k = uint32_t(rng() % (I + 1));
      t.batch->set_lod_position(k);
      t.single->set_lod_position(k);
    }
    std::vector<uint32_t> splits, collapses;
    const auto front = t.single->front();
    const uint32_t m = 1 + uint32_t(rng() % 60);
    for (uint32_t i = 0; i < m; ++i) {
      const uint32_t n = front[rng() % front.size()];
      if (n >= L) splits.push_back(n);
      // its children too, so that some splits come in chains
      if (n >= L && rng() % 2) {
        for (uint32_t k = 0; k < 2; ++k)
          if (children[2 * n + k] >= L) splits.push_back(children[2 * n + k]);
      }
    }
    std::sort(splits.begin(), splits.end(), std::greater<uint32_t>());
    const uint32_t c = uint32_t(rng() % 120);
    for (uint32_t i = 0; i < c; ++i) collapses.push_back(L + uint32_t(rng() % I));
    if (!splits.empty() && rng() % 2) collapses.push_back(splits[rng() % splits.size()]);  // undone in the same batch
    std::sort(collapses.begin(), collapses.end());
    // A bottom-up sweep over every interior node of one id range: long collapse chains.
    if (rng() % 3 == 0) {
      const uint32_t lo = L + uint32_t(rng() % I), hi = std::min(N, lo + 1 + uint32_t(rng() % 400));
      for (uint32_t n = lo; n < hi; ++n) collapses.push_back(n);
      ++big_net;
    }
    splits.push_back(0);        // a leaf: refused
    splits.push_back(N + 5);    // out of range: refused
    collapses.push_back(N);     // out of range: refused
    apply_both(b, t, splits, collapses, "round " + std::to_string(r));
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_GT(t.batch->counters().splits, rounds);
  EXPECT_GT(t.batch->counters().collapses, rounds);
  EXPECT_GT(big_net, 0u);
}

TEST(RuntimeBatch, RandomBatchesMatchSingleOperationsSpot) { random_batches(built("spot.obj"), 60, 11, false); }
TEST(RuntimeBatch, RandomBatchesMatchSingleOperationsCow) { random_batches(built("cow.obj"), 60, 12, false); }
TEST(RuntimeBatch, RandomBatchesMatchSingleOperationsCubeWithSeams) { random_batches(built("cube"), 60, 13, false); }
TEST(RuntimeBatch, RandomBatchesAfterSliderLayoutMatchSingleOperations) {
  random_batches(built("cow.obj", false, true), 40, 14, true);
  random_batches(built("suzanne.obj", false, true), 40, 15, true);
}

// The editor's use: an order-list window undone and redone (slider steps as one batch),
// also from the slider layout: equal to set_lod_position's cut and to single operations.
TEST(RuntimeBatch, OrderWindowEqualsLodPosition) {
  const Built& b = built("cow.obj", false, true);
  const uint32_t I = b.rh->interior_count();
  const auto order = b.rh->order();
  Twins t = make_twins(b, I / 3);
  std::vector<uint32_t> splits, none;
  for (uint32_t i = I / 3; i > I / 3 - I / 5; --i) splits.push_back(order[i - 1]);
  apply_both(b, t, splits, none, "window down");
  EXPECT_EQ(t.batch->lod_position(), I / 3 - I / 5);
  std::vector<uint32_t> collapses(order.begin() + (I / 3 - I / 5), order.begin() + (I / 2));
  apply_both(b, t, none, collapses, "window up");
  EXPECT_EQ(t.batch->lod_position(), I / 2);
  std::unique_ptr<rt::Instance> ref;
  ASSERT_TRUE(rt::Instance::create(b.rh, &ref).ok());
  ref->set_lod_position(I / 2);
  EXPECT_TRUE(faces_of(*ref) == faces_of(*t.batch));
  // Nothing legal: nothing changes, nothing is reported.
  t.batch->refresh();
  EXPECT_EQ(t.batch->apply(none, collapses), 0u);  // all applied already
  rt::BufferUpdate u = t.batch->refresh();
  EXPECT_TRUE(u.vertex_ranges.empty());
  EXPECT_TRUE(u.index_ranges.empty());
}

// Selection with fold-over checks after batches: the refusals it remembers across a batch
// keep its cuts valid and exact. (The twins' cuts are not compared here: which split a fold-over check refuses
// depends on the order of the front, which a batch does not keep.)
TEST(RuntimeBatch, SelectionAfterBatchesStaysValid) {
  const Built& b = built("spot.obj");
  Twins t = make_twins(b, b.rh->interior_count());
  std::mt19937 rng(21);
  const float dirs[4][3] = {{0.3f, 0.2f, 1.0f}, {-1.0f, 0.4f, 0.2f}, {0.1f, -0.8f, -0.6f}, {0.7f, 0.1f, -0.5f}};
  rt::SelectOptions o;
  o.tau_pixels = 0.8f;
  for (int round = 0; round < 8; ++round) {
    const rt::Camera cam = camera_at(b, 1.5f + 0.4f * float(round % 3), dirs[round % 4]);
    t.batch->select(cam, o);
    ASSERT_EQ(check_instance(b, *t.batch), 0) << "round " << round;
    ASSERT_TRUE(t.shadow.update(*t.batch)) << "round " << round;
    std::vector<uint32_t> splits, collapses;
    const auto front = t.batch->front();
    for (int i = 0; i < 40; ++i) splits.push_back(front[rng() % front.size()]);
    std::sort(splits.begin(), splits.end(), std::greater<uint32_t>());
    for (int i = 0; i < 80; ++i) collapses.push_back(b.rh->leaf_count() + uint32_t(rng() % b.rh->interior_count()));
    std::sort(collapses.begin(), collapses.end());
    t.batch->apply(splits, collapses);
    ASSERT_EQ(check_instance(b, *t.batch), 0) << "round " << round;
  }
  EXPECT_GT(t.batch->counters().refused_foldovers, 0u);
}

}  // namespace
}  // namespace semisimp::test
