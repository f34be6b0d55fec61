//! The one cache of specialised render pipelines, shared by every pass (the engine's and a
//! game's): each pipeline is built on first use for exactly what differs between its variants
//! — the pass it belongs to, the target's format and sample count, and a variant the pass
//! defines (a winding, a blend mode) — and kept until its pass's shader changes or the device
//! is replaced. A pipeline the device refuses is logged once and not built again for that key.
//!
//! Passes build through it in [`Pass::prepare`](super::Pass::prepare)
//! ([`PrepareContext::pipelines`](super::PrepareContext::pipelines)) and look pipelines up in
//! [`Pass::record`](super::Pass::record) ([`RecordContext::pipelines`](super::RecordContext::pipelines)).
use std::collections::HashMap;

/// What one specialised pipeline is built for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct PipelineKey {
    /// The pass (or shader) the pipeline belongs to: by convention its pass label.
    pub pass: &'static str,
    /// The colour target's format.
    pub format: wgpu::TextureFormat,
    /// The colour (and depth) target's sample count.
    pub samples: u32,
    /// What else differs inside the pass (the front face, the blend mode); 0 where nothing does.
    pub variant: u32,
}

impl PipelineKey {
    /// The key of `pass`'s pipeline for a `format` target of `samples` samples, variant 0.
    pub fn new(pass: &'static str, format: wgpu::TextureFormat, samples: u32) -> Self {
        Self {
            pass,
            format,
            samples,
            variant: 0,
        }
    }

    /// The same key for another variant.
    pub fn with_variant(self, variant: u32) -> Self {
        Self { variant, ..self }
    }
}

/// The renderer's render pipelines, by [`PipelineKey`]. Owned by the renderer and handed to
/// every pass.
#[derive(Debug, Default)]
pub struct PipelineCache {
    /// `None`: building failed (logged once; not retried until the pass's pipelines are
    /// replaced or forgotten).
    built: HashMap<PipelineKey, Option<wgpu::RenderPipeline>>,
}

impl PipelineCache {
    /// The pipeline for `key`, built with `build` on first use. `None` when building it failed,
    /// now (the error is logged) or before (nothing is logged again).
    pub fn get_or_build(
        &mut self,
        key: PipelineKey,
        build: impl FnOnce(PipelineKey) -> Result<wgpu::RenderPipeline, String>,
    ) -> Option<&wgpu::RenderPipeline> {
        self.built
            .entry(key)
            .or_insert_with(|| match build(key) {
                Ok(pipeline) => Some(pipeline),
                Err(message) => {
                    log::error!("{message}");
                    None
                }
            })
            .as_ref()
    }

    /// The pipeline for `key` if it was built.
    pub fn get(&self, key: PipelineKey) -> Option<&wgpu::RenderPipeline> {
        self.built.get(&key).and_then(Option::as_ref)
    }

    /// Whether building the pipeline for `key` was tried and failed.
    pub fn failed(&self, key: PipelineKey) -> bool {
        self.built.get(&key).is_some_and(Option::is_none)
    }

    /// The keys of `pass`'s built pipelines, for a pass that rebuilds them all from a new
    /// shader (a key that failed is tried again on its next use after the rebuild).
    pub fn keys_of(&self, pass: &str) -> Vec<PipelineKey> {
        self.built
            .iter()
            .filter(|(k, p)| k.pass == pass && p.is_some())
            .map(|(k, _)| *k)
            .collect()
    }

    /// Replaces every pipeline of `pass` with `pipelines` (a shader reload that built all of
    /// them): the old ones, failures included, are dropped.
    pub fn replace_pass(
        &mut self,
        pass: &str,
        pipelines: impl IntoIterator<Item = (PipelineKey, wgpu::RenderPipeline)>,
    ) {
        self.forget_pass(pass);
        for (key, pipeline) in pipelines {
            if key.pass == pass {
                self.built.insert(key, Some(pipeline));
            }
        }
    }

    /// Drops every pipeline of `pass` (built or failed); they are built again on next use.
    pub fn forget_pass(&mut self, pass: &str) {
        self.built.retain(|k, _| k.pass != pass);
    }

    /// Drops every pipeline (the device they were built on is gone).
    pub fn clear(&mut self) {
        self.built.clear();
    }

    /// Pipelines built (failures not counted).
    pub fn len(&self) -> usize {
        self.built.values().filter(|p| p.is_some()).count()
    }

    /// Whether no pipeline is built.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_failed_build_is_logged_once_and_not_retried_until_forgotten() {
        let mut cache = PipelineCache::default();
        let key = PipelineKey::new("test", wgpu::TextureFormat::Rgba8UnormSrgb, 4).with_variant(1);
        let builds = std::cell::Cell::new(0);
        let refuse = |_: PipelineKey| {
            builds.set(builds.get() + 1);
            Err("refused".to_owned())
        };
        assert!(cache.get_or_build(key, refuse).is_none());
        assert!(cache.get_or_build(key, refuse).is_none());
        assert_eq!(builds.get(), 1, "a failure is not built again");
        assert!(cache.failed(key) && cache.get(key).is_none() && cache.is_empty());
        assert!(
            cache.keys_of("test").is_empty(),
            "only built keys are rebuilt"
        );
        // Another variant of the same pass is its own key.
        assert!(!cache.failed(key.with_variant(0)));
        cache.forget_pass("test");
        assert!(!cache.failed(key), "forgotten: built again on next use");
        cache.get_or_build(key, refuse);
        assert_eq!(builds.get(), 2);
        cache.clear();
        assert!(cache.keys_of("test").is_empty());
    }
}
