#pragma once
// Transparent huge pages for the large host arrays (the populations). With
// Linux's default THP mode "madvise" an allocation gets 2 MiB pages only when
// it asks, before its pages are first touched; without them the kernel's 54
// population streams cross a 4 KiB page every 512 doubles each and miss the
// TLB. numpy asks for every array of 4 MiB or more, so the lbmpy peer had them.
#include <cstddef>

namespace rockscour {

// Ask for huge pages on the 2 MiB-aligned part of [data, data + bytes); call
// before the memory is first written. Returns the bytes advised (0 where the
// system has no THP, the range is under 2 MiB, or the call was refused: the
// memory then works as before, with small pages).
std::size_t adviseHugePages(void* data, std::size_t bytes);

}  // namespace rockscour
