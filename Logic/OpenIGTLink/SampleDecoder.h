#pragma once
// A received message (header + body taken apart) as a DeviceSample for the store.
#include "OpenIGTLink/DeviceStore.h"

namespace mtfn::igtlink {

/// TRANSFORM, POSITION, QTRANS, IMAGE, TDATA, STATUS, STRING; the rest is skipped by size.
bool isDecodedType(const std::string& type);

/// Decode the content for the store (received time left to the caller). InputError
/// naming the field when the content does not fit its type.
DeviceSample decodeSample(const MessageHeader& header, const BodyView& body);

} // namespace mtfn::igtlink
