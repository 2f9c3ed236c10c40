// placeholder: to be written
#include "core/backend_factories.h"
#include "landsight/error.h"
namespace landsight::scalar {
std::unique_ptr<LkStage> make_lk_stage() { throw Error("lk/scalar: not written yet"); }
}
