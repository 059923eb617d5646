// Registers resources/pednav.qrc, which lives in this static library: a static
// library's resources are only linked in when something asks for them.
#include <QtGlobal>

#include "pednav/widgets/resources.hpp"

// Q_INIT_RESOURCE declares qInitResources_pednav() where it is used, so it
// must be used at global scope.
static void initPednavQrc() {
    Q_INIT_RESOURCE(pednav);
}

namespace pednav::widgets {
void initResources() {
    initPednavQrc();
}
}  // namespace pednav::widgets
