#pragma once
#include <vector>

namespace rockscour::dem {

// A block's faces as one flat list: the corners of face k are
// corners[start[k] .. start[k+1]). Why: with one small vector per face, the
// clip of a pile's contacts spent 8 % of its samples waiting on the first
// index of each face (perf, AMD EPYC, 1000 distinct blocks).
struct FaceList {
  std::vector<int> corners, start{0};
  static FaceList of(const std::vector<std::vector<int>>& faces) {
    FaceList out;
    for (const auto& face : faces) {
      out.corners.insert(out.corners.end(), face.begin(), face.end());
      out.start.push_back(int(out.corners.size()));
    }
    return out;
  }
  int size() const { return int(start.size()) - 1; }
};

}  // namespace rockscour::dem
