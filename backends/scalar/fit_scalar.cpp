// placeholder: to be written
#include "core/backend_factories.h"
#include "landsight/error.h"
namespace landsight::scalar {
std::unique_ptr<FitStage> make_fit_stage() { throw Error("fit/scalar: not written yet"); }
}
