#pragma once
// Integer division by a fixed divisor through its floating-point reciprocal:
// host loops that turn cell indices into lines or coordinates once per
// covered cell spent more time in 64-bit divisions than in their own work.

namespace rockscour {

class FixedDivisor {
 public:
  explicit FixedDivisor(long long divisor) : divisor_(divisor), inverse_(1.0 / double(divisor)) {}
  // Exact floor(c / divisor) for 0 <= c < 2^52: the rounded product is off by
  // at most one, which the two comparisons correct.
  long long quotient(long long c) const {
    long long q = (long long)(double(c) * inverse_);
    q -= q * divisor_ > c;
    q += (q + 1) * divisor_ <= c;
    return q;
  }
  long long divisor() const { return divisor_; }

 private:
  long long divisor_;
  double inverse_;
};

}  // namespace rockscour
