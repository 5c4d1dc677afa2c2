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
  // Default options: no scenario, no data, an empty box — invalid for every operation.
  const design::SynthesisOptions synthesis_options;
  const design::FitOptions fit_options;
  const design::FlightLog log;
  const design::IdentificationOptions identification_options;
  const verify::BoundProblem problem;
  const verify::BoundOptions bound_options;
  const verify::CertifyOptions certify_options;
  const verify::FalsifyOptions falsify_options;
  const verify::CertificationOptions certification_options;
  const design::SynthesisSummary synthesis = design::synthesize(synthesis_options);
  EXPECT_EQ(synthesis.status(), Termination::invalid_options) << synthesis.termination;
  const design::FitSummary fit = design::fit(fit_options);
  EXPECT_EQ(fit.status(), Termination::invalid_options) << fit.termination;
  const design::IdentificationSummary identification = design::identify(log, identification_options);
  EXPECT_EQ(identification.status(), Termination::invalid_options) << identification.message;
  const verify::BoundSummary bound = verify::worst_case_bound(problem, bound_options);
  EXPECT_EQ(bound.status(), Termination::invalid_options) << bound.message;
  const verify::Certificate certificate = verify::certify(certify_options);
  EXPECT_EQ(certificate.status(), Termination::invalid_options) << certificate.message;
  const verify::FalsifySummary falsification = verify::falsify(falsify_options);
  EXPECT_EQ(falsification.status(), Termination::invalid_options) << falsification.message;
  const verify::CertificationSummary certification = verify::run_certification(certification_options);
  EXPECT_EQ(certification.status(), Termination::invalid_options) << certification.message;
  for (const std::string* m : {&synthesis.termination, &fit.termination, &identification.message, &bound.message,
                               &certificate.message, &falsification.message, &certification.message})
    EXPECT_NE(m->find("invalid"), std::string::npos) << *m;
}

}  // namespace
}  // namespace qcd
