//! `turbid export mitsuba SCENE.toml --out FILE.xml`: the scene in another renderer's format, for
//! cross-validation (see tools/mitsuba/). What cannot be expressed is printed as a warning and
//! written as a comment at the top of the XML.

use std::path::PathBuf;

use anyhow::Context;
use turbid_render::export::{MitsubaOptions, write_mitsuba};

/// Arguments of `turbid export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    /// The target format.
    #[command(subcommand)]
    pub format: ExportFormat,
}

/// Formats `turbid export` writes.
#[derive(clap::Subcommand)]
pub enum ExportFormat {
    /// Mitsuba 3 XML, with the built meshes as PLY and textures as EXR beside it.
    Mitsuba {
        /// The Turbid scene file.
        scene: PathBuf,
        /// The XML file to write (meshes and textures go into the same folder).
        #[arg(long)]
        out: PathBuf,
        /// Half-extent of the water cube around the camera, metres.
        #[arg(long, default_value_t = 1000.0)]
        water_extent: f32,
        /// Nodes of tabulated phase functions (regular in cos theta).
        #[arg(long, default_value_t = 32769)]
        phase_nodes: usize,
    },
}

/// Writes the export and prints what it could not express.
pub fn run(args: &ExportArgs) -> anyhow::Result<()> {
    match &args.format {
        ExportFormat::Mitsuba {
            scene,
            out,
            water_extent,
            phase_nodes,
        } => {
            if !(*water_extent > 0.0 && water_extent.is_finite()) {
                anyhow::bail!("--water-extent {water_extent} must be a positive number of metres");
            }
            let options = MitsubaOptions {
                water_extent_m: *water_extent,
                phase_nodes: (*phase_nodes).max(3),
                ..Default::default()
            };
            let export = write_mitsuba(scene, out, &options)
                .with_context(|| format!("exporting {} to Mitsuba", scene.display()))?;
            for u in &export.unsupported {
                log::warn!("{u}");
            }
            println!(
                "wrote {} and {} file(s) beside it ({} warning(s))",
                out.display(),
                export.files.len(),
                export.unsupported.len()
            );
            Ok(())
        }
    }
}
