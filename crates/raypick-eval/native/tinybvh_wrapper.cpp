// A C ABI over one tinybvh layout, for raypick-eval's `tinybvh` module.
//
// build.rs compiles this file twice, each time into a static library of its
// own with different instruction-set flags:
//   -mavx2 -mfma : BVH8_CPU, functions named raypick_tinybvh_bvh8_*;
//   -msse4.2     : BVH4_CPU, functions named raypick_tinybvh_bvh4_*.
// The Rust side calls a library only after checking at run time that the
// CPU has its instruction set. `tinybvh` is defined to a name per
// compilation, so the two copies of the header's code share no symbol and
// the linker cannot substitute one for the other.
//
// Builds are single-threaded (NO_THREADED_BUILDS), so build times compare
// with one-thread builds of other engines.
#include <cstdint>
#include <cstddef>
#include <cstring>

#define NO_THREADED_BUILDS
#define TINYBVH_IMPLEMENTATION
#define tinybvh RAYPICK_TINYBVH_NAMESPACE
#include "tiny_bvh.h"

#define RAYPICK_CAT2(a, b) a##b
#define RAYPICK_CAT(a, b) RAYPICK_CAT2(a, b)
#define RAYPICK_FN(name) RAYPICK_CAT(RAYPICK_CAT(raypick_tinybvh_, RAYPICK_TINYBVH_PREFIX), name)

using Layout = RAYPICK_TINYBVH_NAMESPACE::RAYPICK_TINYBVH_LAYOUT;
using RAYPICK_TINYBVH_NAMESPACE::bvhvec3;
using RAYPICK_TINYBVH_NAMESPACE::bvhvec4;

extern "C" {

// The closest hit: t in units of the given direction, barycentrics
// (u weights v1, v weights v2), the triangle's index in the soup.
struct RaypickTinyBvhHit {
    float t, u, v;
    uint32_t prim;
};

// Builds the layout over a triangle soup: `vertices` holds 3 * `triangles`
// points of 4 floats (x, y, z, unused), triangle i being vertices 3i..3i+2.
// tinybvh keeps a pointer to `vertices`: it must outlive the BVH.
// Returns null when allocation fails or there are no triangles.
void* RAYPICK_FN(_build)(const float* vertices, uint32_t triangles) {
    if (vertices == nullptr || triangles == 0) return nullptr;
    try {
        Layout* bvh = new Layout();
        bvh->Build(reinterpret_cast<const bvhvec4*>(vertices), triangles);
        return bvh;
    } catch (...) {
        return nullptr;
    }
}

// Bytes of the node and leaf data the traversal reads (tinybvh's blocks
// are 64-byte cache lines); not the intermediate BVHs it keeps for refits.
size_t RAYPICK_FN(_bytes)(const void* bvh) {
    return static_cast<size_t>(static_cast<const Layout*>(bvh)->usedBlocks) * 64;
}

// The closest hit along origin + t * direction, 0 < t < min(t_max, 1e30). The
// direction is used as given (tinybvh's Ray constructor would normalise
// it), so t means what it means to the caller. Returns 1 and fills `hit`
// on a hit, else 0. The caller passes finite values only (tinybvh exits
// the process on NaN).
int RAYPICK_FN(_intersect)(const void* bvh, const float* origin, const float* direction, float t_max,
                           RaypickTinyBvhHit* hit) {
    const bvhvec3 o(origin[0], origin[1], origin[2]);
    const bvhvec3 d(direction[0], direction[1], direction[2]);
    // Empty child slots of tinybvh's wide nodes hold boxes near 1e30 that an
    // unbounded ray could enter: the segment stops at tinybvh's own far
    // value, as its default rays do.
    const float far = t_max < BVH_FAR ? t_max : BVH_FAR;
    RAYPICK_TINYBVH_NAMESPACE::Ray ray;
    std::memset(&ray, 0, sizeof ray);
    ray.O = o;
    ray.D = d;
    ray.rD = RAYPICK_TINYBVH_NAMESPACE::tinybvh_rcp(d);
    ray.mask = RAY_MASK_INTERSECT_ALL;
    ray.hit.t = far;
    static_cast<const Layout*>(bvh)->Intersect(ray);
    if (!(ray.hit.t < far)) return 0;
    hit->t = ray.hit.t;
    hit->u = ray.hit.u;
    hit->v = ray.hit.v;
    hit->prim = ray.hit.prim;
    return 1;
}

void RAYPICK_FN(_free)(void* bvh) { delete static_cast<Layout*>(bvh); }

}  // extern "C"
