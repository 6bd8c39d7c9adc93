#pragma once
// STREAM-like copy bandwidth of the default execution space: the memory
// roofline that a bandwidth-bound kernel (the LBM step) is measured against.
namespace rockscour {

struct CopyBandwidth {
  double bytesPerSecond = 0;  // best of the repeats, counting read + write bytes
  double arrayBytes = 0;
  int repeats = 0;
};

CopyBandwidth measureCopyBandwidth(double arrayBytes = 512e6, int repeats = 10);

}  // namespace rockscour
