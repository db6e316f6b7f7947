#include "vtkMTFNOpenIGTLinkFeed.h"

#include "vtkMTFNErrorGuard.h"
#include "vtkMTFNNavigationSession.h"

#include "Navigation/NavigationSession.h"
#include "OpenIGTLink/IgtlClient.h"
#include "OpenIGTLink/NavigationFeed.h"

#include <vtkObjectFactory.h>

vtkStandardNewMacro(vtkMTFNOpenIGTLinkFeed);
vtkCxxSetObjectMacro(vtkMTFNOpenIGTLinkFeed, Session, vtkMTFNNavigationSession);

struct vtkMTFNOpenIGTLinkFeed::Internals {
  std::shared_ptr<mtfn::igtlink::DeviceStore> store = std::make_shared<mtfn::igtlink::DeviceStore>();
  std::unique_ptr<mtfn::igtlink::IgtlClient> client;
  // The engine session the adapter feeds, kept alive while it does; a restarted session
  // (a new engine object) gets a new adapter, which starts from the store's latest values.
  std::shared_ptr<mtfn::NavigationSession> engine;
  std::unique_ptr<mtfn::igtlink::NavigationFeed> feed;
  std::string names;
};

vtkMTFNOpenIGTLinkFeed::vtkMTFNOpenIGTLinkFeed() : Internal(new Internals) {}

vtkMTFNOpenIGTLinkFeed::~vtkMTFNOpenIGTLinkFeed() {
  this->Disconnect();
  this->Internal->feed.reset();
  this->SetSession(nullptr);
}

void vtkMTFNOpenIGTLinkFeed::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Devices: " << this->ImageDeviceName << ", " << this->ToolDeviceName << ", "
     << this->ReferenceDeviceName << "\n";
  os << indent << "Connected: " << this->GetConnected() << "\n";
}

bool vtkMTFNOpenIGTLinkFeed::Connect(const char* host, int port) {
  this->ClearLastError();
  this->Disconnect();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!host || !*host) throw mtfn::InputError("Connect: no host given");
    if (port < 1 || port > 65535)
      throw mtfn::InputError("Connect: port " + std::to_string(port) + " is not in 1..65535");
    mtfn::igtlink::ClientOptions o;
    o.host = host;
    o.port = port;
    this->Internal->feed.reset(); // its "seen" counters belong to the old connection's store
    this->Internal->store->clear();
    this->Internal->client = std::make_unique<mtfn::igtlink::IgtlClient>(o, this->Internal->store);
    this->Internal->client->start();
  });
}

void vtkMTFNOpenIGTLinkFeed::Disconnect() {
  if (!this->Internal->client) return;
  const mtfn::igtlink::ClientStats s = this->Internal->client->stats();
  this->Internal->client->stop();
  this->Internal->client.reset();
  this->LastClientError = s.lastError;
}

bool vtkMTFNOpenIGTLinkFeed::Poll() {
  this->ClearLastError();
  this->PolledFrame = this->PolledNewShot = this->PolledTool = false;
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!this->Session) throw mtfn::InputError("Poll: no Session given");
    std::shared_ptr<mtfn::NavigationSession> engine = this->Session->GetEngineSession();
    if (!engine) throw mtfn::InputError("Poll: the session is not started (call its Start())");
    const std::string names = this->ImageDeviceName + "\n" + this->ToolDeviceName + "\n" + this->ReferenceDeviceName;
    if (engine != this->Internal->engine || names != this->Internal->names || !this->Internal->feed) {
      this->Internal->feed.reset();
      this->Internal->engine = engine;
      this->Internal->names = names;
      this->Internal->feed = std::make_unique<mtfn::igtlink::NavigationFeed>(
          this->Internal->store, *engine,
          mtfn::igtlink::FeedNames{this->ImageDeviceName, this->ToolDeviceName, this->ReferenceDeviceName});
    }
    const mtfn::igtlink::NavigationFeed::Poll p = this->Internal->feed->poll();
    this->PolledFrame = p.frame;
    this->PolledNewShot = p.newShot;
    this->PolledTool = p.tool.has_value();
    this->Session->Update();
  });
}

bool vtkMTFNOpenIGTLinkFeed::GetConnected() {
  return this->Internal->client && this->Internal->client->stats().connected;
}

int vtkMTFNOpenIGTLinkFeed::GetNumberOfConnects() {
  return this->Internal->client ? static_cast<int>(this->Internal->client->stats().connects) : 0;
}

int vtkMTFNOpenIGTLinkFeed::GetNumberOfMessages() {
  return this->Internal->client ? static_cast<int>(this->Internal->client->stats().messages) : 0;
}

int vtkMTFNOpenIGTLinkFeed::GetNumberOfBadMessages() {
  if (!this->Internal->client) return 0;
  const mtfn::igtlink::ClientStats s = this->Internal->client->stats();
  return static_cast<int>(s.badCrc + s.malformed);
}

const char* vtkMTFNOpenIGTLinkFeed::GetLastClientError() {
  if (this->Internal->client) this->LastClientError = this->Internal->client->stats().lastError;
  return this->LastClientError.c_str();
}
