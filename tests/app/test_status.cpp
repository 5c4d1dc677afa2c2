// Issue 21: every operation reports invalid options in its Summary, with the
// common status of core/status.hpp, instead of throwing.
#include <gtest/gtest.h>

#include "design/fit.hpp"
#include "design/identify.hpp"
#include "design/synthesize.hpp"
#include "verify/bound.hpp"
#include "verify/certification.hpp"
#include "verify/certify.hpp"
#include "verify/falsify.hpp"

namespace qcd {
namespace {

TEST(Status, InvalidOptionsAreAReportedResultOfEveryOperation) {
  const design::SynthesisSummary synthesis = design::synthesize(design::SynthesisOptions{});
  EXPECT_EQ(synthesis.status(), Termination::invalid_options) << synthesis.termination;
  const design::FitSummary fit = design::fit(design::FitOptions{});
  EXPECT_EQ(fit.status(), Termination::invalid_options) << fit.termination;
  const design::IdentificationSummary identification = design::identify(design::FlightLog{}, design::IdentificationOptions{});
  EXPECT_EQ(identification.status(), Termination::invalid_options) << identification.message;
  const verify::BoundSummary bound = verify::worst_case_bound(verify::BoundProblem{}, verify::BoundOptions{});
  EXPECT_EQ(bound.status(), Termination::invalid_options) << bound.message;
  const verify::Certificate certificate = verify::certify(verify::CertifyOptions{});
  EXPECT_EQ(certificate.status(), Termination::invalid_options) << certificate.message;
  const verify::FalsifySummary falsification = verify::falsify(verify::FalsifyOptions{});
  EXPECT_EQ(falsification.status(), Termination::invalid_options) << falsification.message;
  const verify::CertificationSummary certification = verify::run_certification(verify::CertificationOptions{});
  EXPECT_EQ(certification.status(), Termination::invalid_options) << certification.message;
  for (const std::string* m : {&synthesis.termination, &fit.termination, &identification.message, &bound.message,
                               &certificate.message, &falsification.message, &certification.message})
    EXPECT_NE(m->find("invalid"), std::string::npos) << *m;
}

}  // namespace
}  // namespace qcd
