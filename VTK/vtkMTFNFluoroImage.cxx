#include "vtkMTFNFluoroImage.h"

#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "Case/FluoroDomain.h"

#include <vtkImageData.h>
#include <vtkObjectFactory.h>

vtkStandardNewMacro(vtkMTFNFluoroImage);

void vtkMTFNFluoroImage::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Polarity: " << (this->Polarity ? "attenuating bright" : "attenuating dark") << "\n";
  os << indent << "I0: " << this->I0 << (this->I0 > 0 ? "\n" : " (the image maximum)\n");
  os << indent << "Flip: " << this->Flip << "\n";
}

bool vtkMTFNFluoroImage::ToLineIntegral(vtkImageData* stored, vtkImageData* out) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!out) throw mtfn::InputError("ToLineIntegral: no output image given");
    const cv::Mat image = mtfnvtk::toImage(stored, "ToLineIntegral: stored image");
    if (this->I0 < 0) throw mtfn::InputError("ToLineIntegral: I0 must be > 0, or 0 for the image maximum");
    mtfn::CArmSpec spec; // only the fields the conversion reads
    spec.width = image.cols;
    spec.height = image.rows;
    spec.intensity = mtfn::CArmSpec::Intensity::Display;
    spec.polarity =
        this->Polarity ? mtfn::CArmSpec::Polarity::AttenuatingBright : mtfn::CArmSpec::Polarity::AttenuatingDark;
    if (this->I0 > 0) spec.i0 = this->I0;
    spec.flip = static_cast<mtfn::CArmSpec::Flip>(this->Flip);
    double sp[3];
    stored->GetSpacing(sp);
    mtfnvtk::fromImage(mtfn::toLineIntegral(image, spec, "ToLineIntegral"), sp[0], sp[1], out);
  });
}
