#include "IO/ITKSupport.h"

#include "Core/Error.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <memory>

namespace mtfn::itkbridge {
namespace {

template <class T>
FloatSamples readAs(itk::ImageIOBase& io, size_t count, unsigned char fill) {
  const std::unique_ptr<T[]> buffer(new T[count]);
  std::memset(buffer.get(), fill, count * sizeof(T));
  io.Read(buffer.get());
  FloatSamples out;
  out.values.assign(buffer.get(), buffer.get() + count);
  // The buffer's last byte: a read short by even one byte leaves it (a multi-byte sample
  // may be half written, so the whole last sample is not the test).
  const auto* end = reinterpret_cast<const unsigned char*>(buffer.get() + count);
  out.tailUntouched = *(end - 1) == fill;
  return out;
}

} // namespace

FloatSamples readScalarsAsFloat(itk::ImageIOBase& io, size_t count, unsigned char fill) {
  using C = itk::IOComponentEnum;
  switch (io.GetComponentType()) {
    case C::UCHAR: return readAs<std::uint8_t>(io, count, fill);
    case C::CHAR: return readAs<std::int8_t>(io, count, fill);
    case C::USHORT: return readAs<std::uint16_t>(io, count, fill);
    case C::SHORT: return readAs<std::int16_t>(io, count, fill);
    case C::UINT: return readAs<std::uint32_t>(io, count, fill);
    case C::INT: return readAs<std::int32_t>(io, count, fill);
    case C::ULONG: return readAs<unsigned long>(io, count, fill);
    case C::LONG: return readAs<long>(io, count, fill);
    case C::ULONGLONG: return readAs<unsigned long long>(io, count, fill);
    case C::LONGLONG: return readAs<long long>(io, count, fill);
    case C::FLOAT: return readAs<float>(io, count, fill);
    case C::DOUBLE: return readAs<double>(io, count, fill);
    default:
      throw InputError("its voxel type " + itk::ImageIOBase::GetComponentTypeAsString(io.GetComponentType()) +
                       " is not supported");
  }
}

namespace {

/// Drop a leading "name: " when name is one word (a function or class name).
std::string withoutLeadingName(const std::string& text) {
  const size_t colon = text.find(": ");
  if (colon == std::string::npos || colon == 0 || text.find(' ') < colon) return text;
  return text.substr(colon + 2);
}

} // namespace

std::string describe(const itk::ExceptionObject& e) {
  std::string text = e.GetDescription();
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  // "itk::ERROR: NrrdImageIO(0x55d7...): ReadImageInformation: ..." (ITK 5.2), or the
  // older "ITK ERROR: ...": keep what follows the object's address.
  for (const std::string prefix : {"itk::ERROR: ", "ITK ERROR: "}) {
    if (text.compare(0, prefix.size(), prefix) == 0) {
      const size_t end = text.find("): ");
      text = end == std::string::npos ? text.substr(prefix.size()) : withoutLeadingName(text.substr(end + 3));
    }
  }
  // Teem (NRRD) chains "[nrrd] f: trouble [nrrd] g: ..." with the cause last.
  const size_t teem = text.rfind("[nrrd] ");
  if (teem != std::string::npos) text = withoutLeadingName(text.substr(teem + 7));
  while (!text.empty() && text.back() == ' ') text.pop_back();
  return text.empty() ? std::string("ITK could not process it") : text;
}

} // namespace mtfn::itkbridge
