#pragma once
// Transparent huge pages for the large host arrays (the populations). With
// Linux's THP mode "madvise" an allocation gets 2 MiB pages only when it
// asks, before its pages are first touched (numpy asks for its large arrays,
// so the lbmpy peer has them). The gain measured is small: 4-7 % on 2
// threads, none on 1 (AMD EPYC, AVX2; pkg/lbm/FluidLattice.cpp); the 54
// population streams' TLB misses are the likely reason, not a measured one.
#include <cstddef>

namespace rockscour {

// Ask for huge pages on the 2 MiB-aligned part of [data, data + bytes); call
// before the memory is first written. Returns the bytes advised (0 where the
// system has no THP, the range is under 2 MiB, or the call was refused: the
// memory then works as before, with small pages).
std::size_t adviseHugePages(void* data, std::size_t bytes);

}  // namespace rockscour
