#pragma once
// A server on a free loopback port and a client for it, the set-up the IGTL benchmark and the
// loopback tests share. The server is started; the client is not (a caller sets its
// observer first, then calls client.start()).
#include "OpenIGTLink/DeviceStore.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/IgtlServer.h"

#include <memory>

namespace mtfn::igtlink {

struct LoopbackLink {
  /// `server.port` is replaced by 0 (a free port) and `client.port` by the server's.
  explicit LoopbackLink(ServerOptions serverOptions = {}, ClientOptions clientOptions = {})
      : server([&] {
          serverOptions.port = 0;
          return serverOptions;
        }()),
        store(std::make_shared<DeviceStore>()),
        client(
            [&] {
              server.start();
              clientOptions.port = server.port();
              return clientOptions;
            }(),
            store) {}

  IgtlServer server;
  std::shared_ptr<DeviceStore> store; ///< what the client received
  IgtlClient client;
};

} // namespace mtfn::igtlink
