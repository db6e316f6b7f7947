#pragma once
// A navigation session fed from an OpenIGTLink server (PlusServer, or `mtfn serve`) by the
// standalone build's client: Connect() starts a background thread that connects (and
// reconnects) and receives; Poll(), called from the caller's loop or a timer, hands what
// arrived since the last call to the session (the reference sensor, the monitor image, the
// tool, newest of each) and refreshes the session's state. Nothing here blocks the caller.
//
// Standalone only (Python): in Slicer, SlicerOpenIGTLink owns the connection and the
// module's logic feeds vtkMTFNNavigationSession from the OpenIGTLinkIF nodes instead.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>
#include <string>

class vtkMTFNNavigationSession;

class VTKMTFN_EXPORT vtkMTFNOpenIGTLinkFeed : public vtkMTFNObject {
public:
  static vtkMTFNOpenIGTLinkFeed* New();
  vtkTypeMacro(vtkMTFNOpenIGTLinkFeed, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// The session to feed (started before the first Poll()).
  virtual void SetSession(vtkMTFNNavigationSession* session);
  vtkGetObjectMacro(Session, vtkMTFNNavigationSession);
  /// OpenIGTLink device names (Plus's defaults).
  void SetImageDeviceName(const char* name) { this->ImageDeviceName = name ? name : ""; }
  const char* GetImageDeviceName() { return this->ImageDeviceName.c_str(); }
  void SetToolDeviceName(const char* name) { this->ToolDeviceName = name ? name : ""; }
  const char* GetToolDeviceName() { return this->ToolDeviceName.c_str(); }
  void SetReferenceDeviceName(const char* name) { this->ReferenceDeviceName = name ? name : ""; }
  const char* GetReferenceDeviceName() { return this->ReferenceDeviceName.c_str(); }

  /// Start receiving from host:port in the background (returns at once; the thread retries
  /// with back-off until the server is there). A running connection is closed first.
  bool Connect(const char* host, int port);
  /// Stop the receiving thread (returns within about 0.1 s).
  void Disconnect();
  /// Hand what arrived to the session and refresh its state. False, with the error, without
  /// a started session. The counts of this call are in GetPolled...().
  bool Poll();
  vtkGetMacro(PolledFrame, bool);   ///< a monitor frame was handed over
  vtkGetMacro(PolledNewShot, bool); ///< ... and it was a new shot
  vtkGetMacro(PolledTool, bool);    ///< a tool sample was navigated

  /// The client's state: connected now, connections made, messages stored, the last error.
  bool GetConnected();
  int GetNumberOfConnects();
  int GetNumberOfMessages();
  int GetNumberOfBadMessages(); ///< bad CRC or malformed content, dropped
  const char* GetLastClientError();

protected:
  vtkMTFNOpenIGTLinkFeed();
  ~vtkMTFNOpenIGTLinkFeed() override;

  vtkMTFNNavigationSession* Session = nullptr;
  std::string ImageDeviceName = "Image_Reference";
  std::string ToolDeviceName = "NeedleToTracker";
  std::string ReferenceDeviceName = "ReferenceToTracker";
  bool PolledFrame = false, PolledNewShot = false, PolledTool = false;
  std::string LastClientError;

private:
  vtkMTFNOpenIGTLinkFeed(const vtkMTFNOpenIGTLinkFeed&) = delete;
  void operator=(const vtkMTFNOpenIGTLinkFeed&) = delete;
  struct Internals;
  std::unique_ptr<Internals> Internal;
};
