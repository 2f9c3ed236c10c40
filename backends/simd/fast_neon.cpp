// placeholder: to be written
#include "core/backend_factories.h"
#include "landsight/error.h"
namespace landsight::neon {
std::unique_ptr<FastStage> make_fast_stage() { throw Error("fast/neon: not written yet"); }
}
