// View: a flat file used in place, from memory and from a memory map, with the same
// checks as decode().
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include "lodh_file.h"
#include "semisimp/format.h"
#include "synthetic.h"

namespace semisimp::format::test {
namespace {

std::vector<uint8_t> flat_file(const Asset& a) {
  EncodeOptions o;
  o.layout = Layout::kFlat;
  std::vector<uint8_t> out;
  EXPECT_TRUE(encode(a, o, &out).ok());
  return out;
}

template <class T>
std::vector<T> concat(const std::vector<T>& a, const std::vector<T>& b) {
  std::vector<T> r = a;
  r.insert(r.end(), b.begin(), b.end());
  return r;
}

template <class T>
std::vector<T> vec(std::span<const T> s) {
  return std::vector<T>(s.begin(), s.end());
}

void expect_view_matches(const View& v, const Asset& a, const uint8_t* base) {
  const Hierarchy& h = a.hierarchy;
  EXPECT_EQ(v.leaf_count(), h.leaf_count);
  EXPECT_EQ(v.node_count(), h.node_count);
  EXPECT_EQ(v.mesh_wedge_count(), a.mesh.wedge_count());
  EXPECT_EQ(v.wedge_count(), h.wedge_count());
  EXPECT_EQ(v.face_count(), a.mesh.face_count());
  EXPECT_EQ(v.material_count(), a.mesh.materials.size());
  EXPECT_EQ(v.attributes(), a.mesh.attributes);
  EXPECT_EQ(vec(v.positions()), h.positions);
  EXPECT_EQ(vec(v.children()), h.children);
  EXPECT_EQ(vec(v.parent()), h.parent);
  EXPECT_EQ(vec(v.error_bound()), h.error_bound);
  EXPECT_EQ(vec(v.qslim_error()), h.qslim_error);
  EXPECT_EQ(vec(v.spheres()), h.spheres);
  EXPECT_EQ(vec(v.cones()), h.cones);
  EXPECT_EQ(vec(v.order()), h.order);
  EXPECT_EQ(vec(v.quadrics()), h.quadrics);
  EXPECT_EQ(vec(v.wedge_node()), h.wedge_node);
  EXPECT_EQ(vec(v.wedge_parent()), h.wedge_parent);
  EXPECT_EQ(vec(v.normals()), concat(a.mesh.wedges.normals, h.interior_wedges.normals));
  EXPECT_EQ(vec(v.uv0()), concat(a.mesh.wedges.uv0, h.interior_wedges.uv0));
  EXPECT_EQ(vec(v.uv1()), concat(a.mesh.wedges.uv1, h.interior_wedges.uv1));
  EXPECT_EQ(vec(v.colors()), concat(a.mesh.wedges.colors, h.interior_wedges.colors));
  EXPECT_EQ(vec(v.joints()), concat(a.mesh.wedges.joints, h.interior_wedges.joints));
  EXPECT_EQ(vec(v.weights()), concat(a.mesh.wedges.weights, h.interior_wedges.weights));
  EXPECT_EQ(vec(v.corners()), a.mesh.corners);
  EXPECT_EQ(vec(v.face_material()), a.mesh.face_material);
  EXPECT_EQ(vec(v.face_death()), h.face_death);
  // In place, and every array on a cache line of the file.
  for (const void* p : {(const void*)v.positions().data(), (const void*)v.children().data(), (const void*)v.parent().data(),
                        (const void*)v.error_bound().data(), (const void*)v.spheres().data(), (const void*)v.cones().data(),
                        (const void*)v.order().data(), (const void*)v.quadrics().data(), (const void*)v.normals().data(),
                        (const void*)v.joints().data(), (const void*)v.corners().data()}) {
    const uint8_t* b = static_cast<const uint8_t*>(p);
    if (!b) continue;
    EXPECT_EQ((b - base) % 64, 0);
  }
}

TEST(View, SpansAreTheAssetArraysInPlace) {
  for (const SyntheticOptions& so : {SyntheticOptions{}, SyntheticOptions{.attributes = 0, .quadrics = false}}) {
    const Asset a = make_synthetic(so);
    const std::vector<uint8_t> file = flat_file(a);
    StatusOr<View> v = View::open(file.data(), file.size());
    ASSERT_TRUE(v.ok()) << v.status().to_string();
    expect_view_matches(*v, a, file.data());
    EXPECT_GE(static_cast<const void*>(v->positions().data()), static_cast<const void*>(file.data()));
    EXPECT_LT(static_cast<const void*>(v->positions().data()), static_cast<const void*>(file.data() + file.size()));
  }
}

TEST(View, WorksOnAMemoryMap) {
  const Asset a = make_synthetic({.nx = 20, .ny = 17});
  const std::vector<uint8_t> file = flat_file(a);
  char path[] = "/tmp/semisimp_view_XXXXXX";
  const int fd = mkstemp(path);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(write(fd, file.data(), file.size()), ssize_t(file.size()));
  void* map = mmap(nullptr, file.size(), PROT_READ, MAP_PRIVATE, fd, 0);
  ASSERT_NE(map, MAP_FAILED);
  const uint8_t* base = static_cast<const uint8_t*>(map);
  StatusOr<View> v = View::open(base, file.size());
  ASSERT_TRUE(v.ok()) << v.status().to_string();
  expect_view_matches(*v, a, base);
  munmap(map, file.size());
  close(fd);
  unlink(path);
}

TEST(View, RefusesPackedMisalignedAndCorruptFiles) {
  const Asset a = make_synthetic({});
  std::vector<uint8_t> packed;
  ASSERT_TRUE(encode(a, {}, &packed).ok());
  StatusOr<View> v = View::open(packed.data(), packed.size());
  ASSERT_FALSE(v.ok());
  EXPECT_EQ(v.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(v.status().message().find("packed"), std::string::npos);

  const std::vector<uint8_t> file = flat_file(a);
  std::vector<uint8_t> shifted(file.size() + 8);
  uint8_t* odd = shifted.data() + 4;  // 4 mod 8 when the vector is 8-aligned
  if (reinterpret_cast<uintptr_t>(odd) % 8 == 0) ++odd;
  std::memcpy(odd, file.data(), file.size());
  v = View::open(odd, file.size());
  ASSERT_FALSE(v.ok());
  EXPECT_EQ(v.status().code(), StatusCode::kInvalidArgument);
  // decode() copies and accepts any alignment.
  EXPECT_TRUE(decode(odd, file.size()).ok());

  for (size_t n = 0; n < file.size(); n += 7) EXPECT_FALSE(View::open(file.data(), n).ok()) << n;
  std::vector<uint8_t> bad = file;
  bad[bad.size() - 3] ^= 1;
  v = View::open(bad.data(), bad.size());
  EXPECT_EQ(v.status().code(), StatusCode::kChecksumMismatch);
  DecodeOptions fast;
  fast.verify_checksums = false;
  EXPECT_TRUE(View::open(file.data(), file.size(), fast).ok());
}

TEST(View, ChecksTheSmallSectionsToo) {
  const Asset a = make_synthetic({});
  RawFile raw = split_file(flat_file(a));
  find_section(raw, "JOUR")->bytes = {0xC3, 0x28};  // not UTF-8
  const std::vector<uint8_t> bad = join_file(raw);
  StatusOr<View> v = View::open(bad.data(), bad.size());
  ASSERT_FALSE(v.ok());
  EXPECT_EQ(v.status().code(), StatusCode::kInvalidData);
  EXPECT_EQ(decode(bad.data(), bad.size()).status().code(), StatusCode::kInvalidData);
}

}  // namespace
}  // namespace semisimp::format::test
