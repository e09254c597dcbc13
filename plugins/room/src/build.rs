//! A whole room from a bundle: the layout and the mesh, fitted side by side, and the files
//! `vispi room` writes (`room.glb`, `layout.ron`, `room-report.json`).
//!
//! The mesh and the layout read the same depth and do not depend on each other, so they run in
//! parallel; a camera height given by the user rescales both afterwards (a uniform scale maps
//! the mesh of the depth to the mesh of the scaled depth exactly).

use std::path::Path;
use std::time::Instant;

use pano::{Bundle, Plane, Signal, image_io};
use serde::{Deserialize, Serialize};

use crate::error::RoomError;
use crate::glb::write_glb;
use crate::layout::{Layout, LayoutFit, LayoutOptions, MAX_PLAUSIBLE_WALLS, Opening, fit_layout};
use crate::mesh::{MeshOptions, MeshStats, RoomMesh, build_mesh};
use crate::shell::{self, Shell};

/// The signals a room needs: depth for both parts, labels for the layout.
pub const NEEDED: [Signal; 2] = [Signal::Depth, Signal::Semantic];
/// Used when present: normals give wall directions and the mesh's shading normals; the emptied
/// panorama is the mesh's texture, or the photo where there is none (`vispi infer --geometric`
/// empties nothing); what the mask marks went and is left out of the layout's fit
/// ([`crate::layout::labels_without`]).
pub const WANTED: [Signal; 4] = [Signal::Normal, Signal::Empty, Signal::Rgb, Signal::Mask];

/// File names inside the output folder.
pub const GLB_FILE: &str = "room.glb";
pub const LAYOUT_FILE: &str = "layout.ron";
pub const REPORT_FILE: &str = "room-report.json";

#[derive(Clone, Debug, Default, PartialEq)]
pub struct RoomOptions {
    pub layout: LayoutOptions,
    pub mesh: MeshOptions,
    pub geometry: Geometry,
}

/// What the room is drawn as: the layout's planes, the network's depth as a mesh, or (auto) the
/// planes when the layout is plausible ([`choose_geometry`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Geometry {
    #[default]
    Auto,
    Planar,
    Depth,
}

impl Geometry {
    pub fn label(self) -> &'static str {
        match self {
            Geometry::Auto => "auto",
            Geometry::Planar => "planar",
            Geometry::Depth => "depth",
        }
    }
}

/// The geometry a room was asked for, the one it got, and why.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GeometryChoice {
    pub asked: Geometry,
    /// [`Geometry::Planar`] or [`Geometry::Depth`].
    pub used: Geometry,
    pub reason: String,
}

/// Which geometry a room with `layout` gets when `asked`: auto takes the planes of a layout that
/// can be a room's ([`Layout::check`]), is Manhattan and has at most [`MAX_PLAUSIBLE_WALLS`]
/// walls, and the depth mesh otherwise (rooms that are not Manhattan); planar asked of a layout
/// that cannot be planes gets the depth mesh, with the reason.
pub fn choose_geometry(asked: Geometry, layout: &Layout) -> GeometryChoice {
    let walls = layout.walls.len();
    let (used, reason) = match (asked, layout.check()) {
        (Geometry::Depth, _) => (Geometry::Depth, "asked".to_string()),
        (Geometry::Planar, Ok(())) => (Geometry::Planar, "asked".to_string()),
        (Geometry::Planar, Err(problem)) => (
            Geometry::Depth,
            format!("planar asked, but the layout cannot be the room's planes: {problem}"),
        ),
        (Geometry::Auto, Err(problem)) => (
            Geometry::Depth,
            format!("the layout cannot be the room's planes: {problem}"),
        ),
        (Geometry::Auto, Ok(())) if !layout.manhattan => (
            Geometry::Depth,
            "the layout is not Manhattan: the depth mesh keeps the room's own shape".to_string(),
        ),
        (Geometry::Auto, Ok(())) if walls > MAX_PLAUSIBLE_WALLS => (
            Geometry::Depth,
            format!("{walls} walls is more than a plausible room's {MAX_PLAUSIBLE_WALLS}"),
        ),
        (Geometry::Auto, Ok(())) => (
            Geometry::Planar,
            format!("the layout is plausible: {walls} Manhattan walls"),
        ),
    };
    GeometryChoice {
        asked,
        used,
        reason,
    }
}

/// The emptied room: its mesh and its layout, in one metric world frame.
#[derive(Clone, Debug)]
pub struct Room {
    /// The room's surface: the layout's planes (a few dozen triangles, for a material that
    /// projects the panorama per fragment) or the depth mesh.
    pub mesh: RoomMesh,
    /// Behind a depth mesh, a closed surface that its tears show instead of the void
    /// ([`shell::backing`]).
    pub backing: Option<Shell>,
    pub mesh_stats: MeshStats,
    pub fit: LayoutFit,
    pub geometry: GeometryChoice,
    /// Wall-clock seconds of the build (mesh and layout together).
    pub seconds: f64,
}

impl Room {
    /// What the GPU draws: the surface and its backing.
    pub fn drawn_mesh(&self) -> RoomMesh {
        let mut mesh = self.mesh.clone();
        if let Some(backing) = &self.backing {
            mesh.append(&backing.to_room_mesh());
        }
        mesh
    }

    /// What `room.glb` holds: the same surfaces with UVs a glTF viewer can interpolate (the
    /// planes refined to [`shell::GLTF_MAX_EDGE_RAD`]).
    pub fn gltf_mesh(&self) -> RoomMesh {
        let refined = |shell: &Shell| {
            let mut shell = shell.clone();
            shell.refine(shell::GLTF_MAX_EDGE_RAD);
            shell.to_room_mesh()
        };
        match (&self.geometry.used, &self.backing) {
            (Geometry::Planar, _) => shell::planar_shell(&self.fit.layout)
                .map(|s| refined(&s))
                .unwrap_or_else(|_| self.mesh.clone()),
            (_, Some(backing)) => {
                let mut mesh = self.mesh.clone();
                mesh.append(&refined(backing));
                mesh
            }
            (_, None) => self.mesh.clone(),
        }
    }
}

/// Builds the room of `bundle`, which must hold depth and semantics (and uses normals if
/// present): its layout fitted to the depth, drawn as `options.geometry` says
/// ([`choose_geometry`]). The depth mesh is built only when it is drawn.
pub fn build_room(bundle: &Bundle, options: &RoomOptions) -> Result<Room, RoomError> {
    let started = Instant::now();
    let depth = bundle.depth_m.as_ref().ok_or(RoomError::MissingSignal {
        signal: Signal::Depth,
    })?;
    let semantic = bundle.semantic.as_ref().ok_or(RoomError::MissingSignal {
        signal: Signal::Semantic,
    })?;
    let semantic = &*crate::layout::labels_without(semantic, bundle.mask.as_ref());
    let normal = bundle.normal.as_ref();
    if options.geometry != Geometry::Depth {
        let fit = fit_layout(depth, semantic, normal, &options.layout)?;
        let layout = fit.layout.clone();
        return finish(bundle, &fit, &layout, options, started);
    }
    // Asked for the depth mesh: it does not wait for the layout.
    let (mesh, fit) = rayon::join(
        || build_mesh(depth, normal, &options.mesh),
        || fit_layout(depth, semantic, normal, &options.layout),
    );
    let (mut mesh, mut mesh_stats) = mesh?;
    let fit = fit?;
    if fit.scale != 1.0 {
        mesh.scale(fit.scale as f32);
        mesh_stats.scale(fit.scale);
    }
    Ok(Room {
        backing: Some(shell::backing(Some(&fit.layout), far_m(depth) * fit.scale)),
        mesh,
        mesh_stats,
        geometry: choose_geometry(Geometry::Depth, &fit.layout),
        fit,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The room of `bundle` with the user's `layout` instead of the one fitted to its depth
/// (`fitted`, from [`build_room`] with the same options). Drawn as planes, it is `layout`'s;
/// drawn as the depth mesh, the depth that lay on the fitted layout's planes moves to the new
/// planes ([`crate::planar::replan`]) and the mesh is rebuilt from it.
pub fn rebuild_room(
    bundle: &Bundle,
    fitted: &LayoutFit,
    layout: &Layout,
    options: &RoomOptions,
) -> Result<Room, RoomError> {
    finish(bundle, fitted, layout, options, Instant::now())
}

/// The room of `layout` as its geometry is chosen.
fn finish(
    bundle: &Bundle,
    fitted: &LayoutFit,
    layout: &Layout,
    options: &RoomOptions,
    started: Instant,
) -> Result<Room, RoomError> {
    let depth = bundle.depth_m.as_ref().ok_or(RoomError::MissingSignal {
        signal: Signal::Depth,
    })?;
    let mut fit = fitted.clone();
    if layout != &fitted.layout {
        fit.layout = layout.clone();
        fit.hidden_walls = layout.guessed_walls.len();
        fit.wall_warnings.clear();
    }
    let geometry = choose_geometry(options.geometry, layout);
    let scale = fitted.scale as f32;
    if geometry.used == Geometry::Planar {
        let built = Instant::now();
        let mesh = shell::planar_mesh(layout, None)?;
        let mut mesh_stats = planar_stats(layout, depth, scale, &mesh);
        mesh_stats.seconds = built.elapsed().as_secs_f64();
        return Ok(Room {
            mesh,
            backing: None,
            mesh_stats,
            fit,
            geometry,
            seconds: started.elapsed().as_secs_f64(),
        });
    }
    let scaled = depth.map(|d| d * scale);
    let (mesh, mesh_stats) = if layout == &fitted.layout {
        build_mesh(&scaled, bundle.normal.as_ref(), &options.mesh)?
    } else {
        let (depth, normal, _) =
            crate::planar::replan(&scaled, bundle.normal.as_ref(), &fitted.layout, layout);
        build_mesh(&depth, normal.as_ref(), &options.mesh)?
    };
    Ok(Room {
        mesh,
        backing: Some(shell::backing(Some(layout), far_m(&scaled))),
        mesh_stats,
        fit,
        geometry,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// The farthest known depth, metres (0 when none is known).
fn far_m(depth_m: &Plane<f32>) -> f64 {
    let far = depth_m
        .data()
        .iter()
        .copied()
        .filter(|&d| pano::bundle::depth_is_known(d))
        .fold(0.0f32, f32::max);
    f64::from(far)
}

/// Every this many pixels in each direction, the planar room's depth is compared with the
/// input's ([`planar_stats`]): 1/16 of the rays, enough for an RMS to a few per cent.
const PLANAR_STATS_STEP: u32 = 4;

/// The statistics of a planar room's mesh: its size, and how far the input depth times `scale`
/// lies from its planes along each ray (every [`PLANAR_STATS_STEP`]-th pixel of known depth that
/// the layout's planes meet).
fn planar_stats(layout: &Layout, depth_m: &Plane<f32>, scale: f32, mesh: &RoomMesh) -> MeshStats {
    let (width, height) = depth_m.size();
    let eq = pano::Equirect { width, height };
    let mut errors: Vec<f64> = Vec::new();
    let mut unknown = 0;
    for y in (0..height).step_by(PLANAR_STATS_STEP as usize) {
        for x in (0..width).step_by(PLANAR_STATS_STEP as usize) {
            let d = depth_m.get(x, y);
            if !pano::bundle::depth_is_known(d) {
                unknown += 1;
                continue;
            }
            if let Some((t, _, _)) = crate::planar::cast(layout, eq.dir_from_pixel_f64(x, y)) {
                errors.push((f64::from(d * scale) - t).abs());
            }
        }
    }
    errors.sort_by(f64::total_cmp);
    let n = errors.len().max(1) as f64;
    let at = |q: f64| {
        errors
            .get(((errors.len() as f64 - 1.0) * q).round().max(0.0) as usize)
            .copied()
            .unwrap_or(0.0)
    };
    MeshStats {
        vertices: mesh.vertex_count(),
        triangles: mesh.triangle_count(),
        unknown_depth_pixels: unknown,
        covered_pixels: errors.len(),
        tolerance_scale: 1.0,
        depth_error_rms_m: (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        depth_error_p99_m: at(0.99),
        depth_error_max_m: at(1.0),
        ..MeshStats::default()
    }
}

/// The layout a photo's lines gave (`vispi infer` writes it as this file of the bundle).
pub const GEOMETRIC_LAYOUT_FILE: &str = "geometric-layout.ron";

/// What backs one layout of a room (`manhattan::choose` measures it).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LayoutSupport {
    pub walls: usize,
    /// Share of the floor, ceiling and wall pixels whose depth the layout explains
    /// ([`crate::planar::depth_support`]).
    pub depth: f64,
    /// Share of the directions around the camera whose floor or ceiling boundary a line of the
    /// photo backs.
    pub lines: f64,
    /// The ceiling's height above the camera over the camera's above the floor.
    pub ceiling_ratio: f64,
}

/// The depth's fit and the photo's lines' layout side by side, and which the room got.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LayoutVerdict {
    pub fit: LayoutSupport,
    pub lines: LayoutSupport,
    pub take_lines: bool,
}

/// The lines' layout at the depth's scale ([`scaled_to_floor`]) with the fit's doors and
/// windows moved onto it: lines give the walls, the network's labels the openings. Each opening
/// goes to the nearest wall within 0.5 m running the same way, at the same place along it.
pub fn lines_layout(fit: &LayoutFit, geometric: &Layout) -> Option<Layout> {
    let mut layout = scaled_to_floor(geometric, fit.layout.floor_y)?;
    let from = &fit.layout;
    for o in &from.openings {
        if o.wall >= from.walls.len() {
            continue;
        }
        let (a, b) = from.wall(o.wall);
        let dir = (b - a).normalize_or_zero();
        let (p0, p1) = (a + dir * o.along_m[0], a + dir * o.along_m[1]);
        let mid = (p0 + p1) / 2.0;
        let best = (0..layout.walls.len())
            .filter_map(|j| {
                let (c, d) = layout.wall(j);
                let e = (d - c).normalize_or_zero();
                if e.dot(dir).abs() < 0.9 {
                    return None;
                }
                let t = (mid - c).dot(e).clamp(0.0, c.distance(d));
                let gap = (c + e * t).distance(mid);
                (gap < 0.5).then_some((j, gap, c, e, c.distance(d)))
            })
            .min_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((j, _, c, e, len)) = best {
            let (s0, s1) = ((p0 - c).dot(e), (p1 - c).dot(e));
            let along = [s0.min(s1).clamp(0.0, len), s0.max(s1).clamp(0.0, len)];
            if along[1] - along[0] > 0.05 {
                layout.openings.push(Opening {
                    wall: j,
                    along_m: along,
                    bottom_y: o.bottom_y.max(layout.floor_y),
                    top_y: o.top_y.min(layout.ceiling_y),
                    ..o.clone()
                });
            }
        }
    }
    Some(layout)
}

/// `layout` scaled about the camera so its floor is at `floor_y` (the lines give shape, the
/// depth the mesh's scale); `None` when either floor is not below the camera.
pub fn scaled_to_floor(layout: &Layout, floor_y: f32) -> Option<Layout> {
    let s = floor_y / layout.floor_y;
    if !(s.is_finite() && s > 0.0 && floor_y < 0.0) {
        return None;
    }
    let mut scaled = layout.clone();
    scaled.floor_y = floor_y;
    scaled.ceiling_y *= s;
    for c in &mut scaled.walls {
        *c *= s;
    }
    for o in &mut scaled.openings {
        o.along_m = o.along_m.map(|a| a * s);
        o.bottom_y *= s;
        o.top_y *= s;
    }
    Some(scaled)
}

/// What `room-report.json` holds and `vispi room` prints.
#[derive(Clone, Debug, Serialize)]
pub struct RoomReport {
    pub floor_y: f32,
    pub ceiling_y: f32,
    /// The wall polygon's corners `[x, z]` in order (metres, world frame).
    pub walls: Vec<[f32; 2]>,
    pub triangles: usize,
    /// RMS depth error of the mesh against the input depth, metres.
    pub depth_error_m: f64,
    /// Seconds to build mesh and layout (loading and writing apart).
    pub seconds: f64,
    pub openings: usize,
    pub manhattan: bool,
    pub hidden_walls: usize,
    pub guessed_walls: usize,
    pub scale: f64,
    pub mesh: MeshStats,
    pub warnings: Vec<String>,
    /// What the room is drawn as (planes or depth mesh) and why.
    pub geometry: GeometryChoice,
    /// Triangles of `room.glb` (the planes refined for linear UVs), once it is written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub gltf_triangles: Option<usize>,
    /// How the walls were chosen, when the photo's lines offered a layout too.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layout_choice: Option<LayoutVerdict>,
}

impl RoomReport {
    pub fn new(room: &Room) -> Self {
        let layout = &room.fit.layout;
        RoomReport {
            floor_y: layout.floor_y,
            ceiling_y: layout.ceiling_y,
            walls: layout.walls.iter().map(|c| [c.x, c.y]).collect(),
            triangles: room.mesh.triangle_count()
                + room.backing.as_ref().map_or(0, |b| b.triangles.len()),
            depth_error_m: room.mesh_stats.depth_error_rms_m,
            seconds: room.seconds,
            openings: layout.openings.len(),
            manhattan: layout.manhattan,
            hidden_walls: room.fit.hidden_walls,
            guessed_walls: layout.guessed_walls.len(),
            scale: room.fit.scale,
            mesh: room.mesh_stats.clone(),
            warnings: [&room.fit.warnings[..], &room.fit.wall_warnings[..]].concat(),
            geometry: room.geometry.clone(),
            gltf_triangles: None,
            layout_choice: None,
        }
    }
}

impl std::fmt::Display for RoomReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "floor y {:.3} m, ceiling y {:.3} m (height {:.3} m), {} walls ({}), {} openings",
            self.floor_y,
            self.ceiling_y,
            self.ceiling_y - self.floor_y,
            self.walls.len(),
            if self.manhattan {
                "Manhattan"
            } else {
                "general polygon"
            },
            self.openings
        )?;
        let corners: Vec<String> = self
            .walls
            .iter()
            .map(|[x, z]| format!("({x:.3}, {z:.3})"))
            .collect();
        writeln!(f, "corners (x, z) m: {}", corners.join(" "))?;
        writeln!(
            f,
            "geometry: {} ({}{})",
            self.geometry.used.label(),
            self.geometry.reason,
            if self.geometry.asked == Geometry::Auto {
                ", auto"
            } else {
                ""
            }
        )?;
        writeln!(
            f,
            "mesh: {} triangles drawn, {} vertices, depth error RMS {:.4} m, max {:.4} m{}",
            self.triangles,
            self.mesh.vertices,
            self.depth_error_m,
            self.mesh.depth_error_max_m,
            if self.geometry.used == Geometry::Planar {
                " (the input depth against the planes)"
            } else {
                ""
            }
        )?;
        writeln!(f, "built in {:.3} s", self.seconds)?;
        if let Some(c) = &self.layout_choice {
            let side = |name: &str, s: &LayoutSupport| {
                format!(
                    "{name} {} walls, {:.0} % of the depth, lines along {:.0} % of the \
                     directions, ceiling {:.2}× the camera height",
                    s.walls,
                    100.0 * s.depth,
                    100.0 * s.lines,
                    s.ceiling_ratio
                )
            };
            writeln!(
                f,
                "layout from the {}: {}; {}",
                if c.take_lines {
                    "photo's lines"
                } else {
                    "depth's fit"
                },
                side("fit", &c.fit),
                side("lines", &c.lines)
            )?;
        }
        for w in &self.warnings {
            writeln!(f, "warning: {w}")?;
        }
        Ok(())
    }
}

/// Writes `room.glb` (the room's [`Room::gltf_mesh`] textured with `texture`), `layout.ron` and
/// `room-report.json` into `dir` (created when missing), each atomically; the report gets the
/// glTF's triangle count.
pub fn write_room(
    dir: &Path,
    room: &Room,
    texture: &Plane<[u8; 3]>,
    report: &mut RoomReport,
) -> Result<(), RoomError> {
    std::fs::create_dir_all(dir).map_err(|error| pano::PanoError::Io {
        path: dir.to_path_buf(),
        error,
    })?;
    let mesh = room.gltf_mesh();
    report.gltf_triangles = Some(mesh.triangle_count());
    write_glb(&dir.join(GLB_FILE), &mesh, texture)?;
    image_io::write_text(&dir.join(LAYOUT_FILE), &layout_ron(&room.fit.layout)?)?;
    let json = serde_json::to_string_pretty(report).map_err(|e| RoomError::Encode {
        what: REPORT_FILE,
        reason: e.to_string(),
    })?;
    image_io::write_text(&dir.join(REPORT_FILE), &json)?;
    Ok(())
}

/// The layout as the RON text of `layout.ron`.
pub fn layout_ron(layout: &Layout) -> Result<String, RoomError> {
    ron::ser::to_string_pretty(layout, ron::ser::PrettyConfig::default()).map_err(|e| {
        RoomError::Encode {
            what: LAYOUT_FILE,
            reason: e.to_string(),
        }
    })
}

/// Reads a `layout.ron`.
pub fn read_layout(path: &Path) -> Result<Layout, RoomError> {
    let text = std::fs::read_to_string(path).map_err(|error| pano::PanoError::Io {
        path: path.to_path_buf(),
        error,
    })?;
    ron::from_str(&text).map_err(|source| RoomError::BadLayoutFile {
        path: path.to_path_buf(),
        source: Box::new(source),
    })
}
