//! The registry of saved model kinds: [`load_model`] reads the kind tag a model's
//! [`Classifier::save`] wrote and hands the payload to the type it names, so the trait does
//! not list its implementors and the models do not know the registry. A new model kind
//! writes with `classifier::save_tagged(SAVED_KIND, ...)` and adds one arm here.

use crate::blend::Blend;
use crate::classifier::{Classifier, Envelope};
use crate::error::{ModelError, Result};
use crate::minirocket::MiniRocket;
use crate::mixture::{FmmClassifier, HmmClassifier, FMM_KIND, HMM_KIND};
use crate::mr_hydra::MultiRocketHydra;
use crate::neural::ensemble::SeedEnsemble;
use crate::neural::fusion::FusionClassifier;
use crate::neural::NeuralClassifier;
use crate::pnn::Pnn;
use crate::self_supervised::SelfSupervisedSvm;
use crate::svm::Svm;

/// Restores a model written by [`Classifier::save`].
pub fn load_model(bytes: &[u8]) -> Result<Box<dyn Classifier>> {
    let saved = Envelope::read(bytes)?;
    Ok(match saved.kind.as_str() {
        crate::svm::SAVED_KIND => Box::new(saved.model::<Svm>()?),
        crate::pnn::SAVED_KIND => Box::new(saved.model::<Pnn>()?),
        crate::minirocket::SAVED_KIND => Box::new(saved.model::<MiniRocket>()?),
        crate::mr_hydra::SAVED_KIND => Box::new(saved.model::<MultiRocketHydra>()?),
        FMM_KIND => Box::new(saved.model::<FmmClassifier>()?),
        HMM_KIND => Box::new(saved.model::<HmmClassifier>()?),
        crate::self_supervised::SAVED_KIND => Box::new(saved.model::<SelfSupervisedSvm>()?),
        crate::neural::SAVED_KIND => Box::new(NeuralClassifier::from_saved(saved.model()?)?),
        crate::neural::ensemble::SAVED_KIND => Box::new(SeedEnsemble::from_saved(saved.model()?)?),
        crate::blend::SAVED_KIND => Box::new(Blend::from_saved(saved.model()?, load_model)?),
        crate::neural::fusion::SAVED_KIND => {
            Box::new(FusionClassifier::from_saved(saved.model()?)?)
        }
        other => return Err(ModelError::UnknownModelKind {
            kind: other.to_string(),
            known:
                "svm, pnn, minirocket, multirocket-hydra, fmm, hmm, self-supervised-svm, neural, seed-ensemble, fusion, blend"
                    .into(),
        }),
    })
}
