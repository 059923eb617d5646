// The icons and other resources of the widgets library (resources/pednav.qrc).
#pragma once

namespace pednav::widgets {
/// Makes ":/pednav/..." available; call once before using them (idempotent).
void initResources();
}  // namespace pednav::widgets
