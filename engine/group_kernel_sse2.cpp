// The SSE2 path (the x86-64 baseline): two groups in one register (two registers of two
// lanes measured slower: 117 against 103 us for the bunny step).
#define OPH_KERNEL_NS sse2_path
#include "engine/group_kernel_impl.hpp"

namespace oph::kernels {
#if defined(__SSE2__)
constinit const GroupKernel sse2_kernel = sse2_path::make_kernel<sse2_path::Pack<sse2_path::D2, 1>, sse2_path::Pack<sse2_path::D2, 2>, false>();
#else
constinit const GroupKernel sse2_kernel = {};
#endif
}  // namespace oph::kernels
