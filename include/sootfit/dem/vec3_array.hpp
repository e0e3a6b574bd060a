#pragma once
// Vectors stored as three arrays of components (structure of arrays), so
// that a loop over them reads contiguous doubles and the compiler can
// vectorise it.
#include <cstddef>
#include <vector>

#include "sootfit/dem/particles.hpp"

namespace sootfit::dem {

struct Vec3Array {
  std::vector<double> x, y, z;

  explicit Vec3Array(std::size_t n = 0) : x(n, 0.0), y(n, 0.0), z(n, 0.0) {}
  std::size_t size() const { return x.size(); }
  void resize(std::size_t n) {
    x.resize(n, 0.0);
    y.resize(n, 0.0);
    z.resize(n, 0.0);
  }
  Vec3 get(std::size_t k) const { return {x[k], y[k], z[k]}; }
  void set(std::size_t k, const Vec3& v) {
    x[k] = v.x();
    y[k] = v.y();
    z[k] = v.z();
  }
  void erase(std::size_t k) {
    const auto at = static_cast<std::ptrdiff_t>(k);
    x.erase(x.begin() + at);
    y.erase(y.begin() + at);
    z.erase(z.begin() + at);
  }
};

}  // namespace sootfit::dem
