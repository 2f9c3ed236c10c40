// placeholder: to be written
#include "core/backend_factories.h"
#include "landsight/error.h"
namespace landsight::scalar {
std::unique_ptr<FastStage> make_fast_stage() { throw Error("fast/scalar: not written yet"); }
}
