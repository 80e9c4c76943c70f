// The scalar path: one group at a time in plain doubles (the reference the others match).
#define OPH_KERNEL_NS scalar_path
#include "engine/group_kernel_impl.hpp"

namespace oph::kernels {
constinit const GroupKernel scalar_kernel = scalar_path::make_kernel<double, double, false>();
}  // namespace oph::kernels
