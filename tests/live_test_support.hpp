// The live window on a mock port, for the live window's tests and benchmark.
#pragma once

#include <QTest>

#include <memory>

#include "live_window.hpp"
#include "mock_link_port.hpp"

namespace pednav::test {

/// Connects `lw` to a fresh mock port (protocol `protocol`) and waits (at most 20 s) until the
/// link is open. Returns the port's state (inject bytes with injectBytes), null on failure.
inline std::shared_ptr<MockPortState> connectToMock(app::LiveWindow& lw,
                                                    const char* protocol = "pns-ascii") {
    auto state = std::make_shared<MockPortState>();
    lw.setPortFactoryMaker([state](const app::LinkConfig&) { return mockFactory(state); });
    app::LinkConfig c;
    c.port = "mock";
    c.protocol.name = protocol;
    if (!lw.connectTo(c)) return nullptr;
    if (!QTest::qWaitFor([&] { return lw.isConnected(); }, 20000)) return nullptr;
    return state;
}

}  // namespace pednav::test
