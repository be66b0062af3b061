//! Hall, Faugeras–Toscani (+ radial), Kannala–Brandt, flat and dome port: noise-free truth
//! recovery, OpenCV fisheye comparison, and the flat-port multi-depth test.

mod common;

use common::{Rng, board, poses_in_view, rel, views};
use glam::{DVec2, DVec3};
use turbid_calib::{BoardPose, Model, View, faugeras, fisheye, hall, refractive, zhang};
use turbid_core::camera::{
    Camera, DomePort, FaugerasRadial, FlatPort, Housing, Intrinsics, KannalaBrandt, Lens, Shutter,
};
use turbid_core::refractive_index::RefractiveIndex;

fn camera(lens: Lens) -> Camera {
    Camera {
        width: 640,
        height: 480,
        intrinsics: Intrinsics {
            fx: 610.0,
            fy: 600.0,
            cx: 322.3,
            cy: 236.9,
        },
        lens,
        housing: Housing::None,
        shutter: Shutter::default(),
    }
}

/// A non-coplanar target: two perpendicular 6×5 grids (a calibration "corner" rig).
fn two_plane_view(cam: &Camera) -> (View, BoardPose) {
    let mut pts = Vec::new();
    for j in 0..5 {
        for i in 0..6 {
            pts.push(DVec3::new(0.04 * i as f64 + 0.02, 0.04 * j as f64, 0.0));
            pts.push(DVec3::new(0.0, 0.04 * j as f64, 0.04 * i as f64 + 0.02));
        }
    }
    let pose = BoardPose {
        rotation: DVec3::new(0.25, -0.75, 0.1),
        translation: DVec3::new(-0.08, -0.09, 0.55),
    };
    let v = &views(cam, &pts, &[pose], 0.0, 0)[0];
    (v.clone(), pose)
}

#[test]
#[allow(clippy::needless_range_loop, reason = "row and column index two matrices alike")]
fn hall_recovers_the_projection_matrix() {
    let cam = camera(Lens::Pinhole);
    let (view, pose) = two_plane_view(&cam);
    let h = hall::calibrate(&view).unwrap();
    // The true matrix K [R | t], scaled so that A34 = 1.
    let r = pose.rotation_matrix();
    let k = cam.intrinsics;
    let kr = |row: usize, c: usize| -> f64 {
        let rr = |i: usize, j: usize| r.col(j)[i];
        match row {
            0 => k.fx * rr(0, c) + k.cx * rr(2, c),
            1 => k.fy * rr(1, c) + k.cy * rr(2, c),
            _ => rr(2, c),
        }
    };
    let t = pose.translation;
    let tcol = [k.fx * t.x + k.cx * t.z, k.fy * t.y + k.cy * t.z, t.z];
    for row in 0..3 {
        for c in 0..4 {
            let want = if c < 3 { kr(row, c) } else { tcol[row] } / t.z;
            assert!(
                rel(h.matrix[row][c], want, 1e-3) < 1e-6,
                "A[{row}][{c}] {} vs {want}",
                h.matrix[row][c]
            );
        }
    }
    assert!(h.rms_px < 1e-6);
}

#[test]
fn faugeras_toscani_recovers_intrinsics_and_pose() {
    let cam = camera(Lens::Pinhole);
    let (view, pose) = two_plane_view(&cam);
    let ft = faugeras::calibrate(&view, 640, 480).unwrap();
    let (k, t) = (ft.camera.intrinsics, cam.intrinsics);
    for (a, b) in [(k.fx, t.fx), (k.fy, t.fy), (k.cx, t.cx), (k.cy, t.cy)] {
        assert!(rel(a, b, 1.0) < 1e-6, "{a} vs {b}");
    }
    assert!(
        ft.pose.rotation.abs_diff_eq(pose.rotation, 1e-6) && ft.pose.translation.abs_diff_eq(pose.translation, 1e-6)
    );
}

#[test]
fn faugeras_toscani_radial_recovers_k1() {
    let cam = camera(Lens::FaugerasRadial(FaugerasRadial::new(0.12)));
    let (view, pose) = two_plane_view(&cam);
    // The linear method alone is biased by the distortion ...
    let linear = faugeras::calibrate(&view, 640, 480).unwrap();
    assert!(linear.rms_px > 0.1, "linear rms {}", linear.rms_px);
    // ... the LM refinement recovers everything.
    let cal = faugeras::calibrate_radial(&view, 640, 480).unwrap();
    let k = cal.camera.intrinsics;
    for (a, b) in [(k.fx, 610.0), (k.fy, 600.0), (k.cx, 322.3), (k.cy, 236.9)] {
        assert!(rel(a, b, 1.0) < 1e-6, "{a} vs {b}");
    }
    let Lens::FaugerasRadial(f) = cal.camera.lens else {
        panic!()
    };
    assert!(rel(f.k1, 0.12, 1.0) < 1e-6, "k1 {}", f.k1);
    assert!(cal.poses[0].translation.abs_diff_eq(pose.translation, 1e-6));
}

#[test]
fn kannala_brandt_noise_free_opencv_views_give_the_truth() {
    let d = common::load_opencv("opencv_fisheye.json");
    let cal = fisheye::calibrate(&d.exact, d.width, d.height).unwrap();
    let k = cal.camera.intrinsics;
    for (a, b) in [
        (k.fx, d.k[0][0]),
        (k.fy, d.k[1][1]),
        (k.cx, d.k[0][2] + 0.5),
        (k.cy, d.k[1][2] + 0.5),
    ] {
        assert!(rel(a, b, 1.0) < 1e-6, "{a} vs {b}");
    }
    let Lens::KannalaBrandt(kb) = cal.camera.lens else {
        panic!()
    };
    for (a, b) in [kb.k1, kb.k2, kb.k3, kb.k4].iter().zip(&d.dist) {
        assert!(rel(*a, *b, 1.0) < 1e-6, "{a} vs {b}");
    }
}

/// 0.2 px noise: RMS and fx error no worse than cv::fisheye::calibrate's (within 1e-3 px).
#[test]
fn kannala_brandt_noisy_views_are_at_least_as_good_as_opencv() {
    let d = common::load_opencv("opencv_fisheye.json");
    let cal = fisheye::calibrate(&d.noisy, d.width, d.height).unwrap();
    let fx_err = (cal.camera.intrinsics.fx - d.k[0][0]).abs();
    let cv_fx_err = (d.cv_k[0][0] - d.k[0][0]).abs();
    eprintln!(
        "fisheye ours: rms {:.6} fx err {:.4}; OpenCV: rms {:.6} fx err {:.4}",
        cal.rms_px, fx_err, d.cv_rms, cv_fx_err
    );
    assert!(cal.rms_px <= d.cv_rms + 1e-6);
    assert!(fx_err <= cv_fx_err + 1e-3);
}

fn flat_port() -> FlatPort {
    let mut p = FlatPort::new(0.020, 0.010, RefractiveIndex::Pmma);
    p.normal = DVec3::new(0.01, -0.015, 1.0).normalize();
    p
}

fn flat_port_data(sigma: f64) -> (Camera, Camera, Vec<BoardPose>, Vec<View>) {
    // A wide lens (about 70° horizontally): refraction at a flat port matters most off axis.
    let mut in_air = camera(Lens::BrownConrady(turbid_core::camera::BrownConrady::new(
        -0.05, 0.01, 0.0, 0.0, 0.0,
    )));
    in_air.intrinsics.fx = 450.0;
    in_air.intrinsics.fy = 450.0;
    let truth = in_air.clone().with_housing(Housing::FlatPort(flat_port()));
    let pts = board(9, 6, 0.04);
    let poses = poses_in_view(&truth, &pts, 20, 0.3, 1.6, 0.6, 11);
    let v = views(&truth, &pts, &poses, sigma, 12);
    (in_air, truth, poses, v)
}

#[test]
fn flat_port_noise_free_recovers_distance_and_normal() {
    let (in_air, _, poses, v) = flat_port_data(0.0);
    let start = FlatPort::new(0.03, 0.010, RefractiveIndex::Pmma);
    let cal = refractive::calibrate_flat_port(&v, &in_air, start, false, 550.0).unwrap();
    let Housing::FlatPort(p) = cal.camera.housing else {
        panic!()
    };
    let t = flat_port();
    assert!(
        rel(p.inner_distance_m, t.inner_distance_m, 1e-3) < 1e-6,
        "d0 {}",
        p.inner_distance_m
    );
    assert!(p.normal.abs_diff_eq(t.normal, 1e-6), "normal {:?}", p.normal);
    assert!(cal.rms_px < 1e-6, "rms {}", cal.rms_px);
    for (a, b) in cal.poses.iter().zip(&poses) {
        assert!(a.translation.abs_diff_eq(b.translation, 1e-6));
    }
}

/// Calibration across depths: on flat-port data (10 mm PMMA at 20 mm, water) with
/// 0.2 px noise, a Brown–Conrady (pinhole + distortion) fit has a small RMS on its views but
/// re-projects planes at 0.25–5 m with > 0.5 px RMS error (one rigid pose refitted over all
/// depths); the refractive model fitted to the same views stays below 0.1 px.
#[test]
fn flat_port_multi_depth_pinhole_fails_refractive_succeeds() {
    let (in_air, truth, _, v) = flat_port_data(0.2);
    let brown = zhang::calibrate(&v, 640, 480, Model::BrownConrady).unwrap();
    let start = FlatPort::new(0.03, 0.010, RefractiveIndex::Pmma);
    let refr = refractive::calibrate_flat_port(&v, &in_air, start, false, 550.0).unwrap();
    let score = |est: &Camera| {
        turbid_eval::metrics::calibration::multi_depth_reprojection(
            |px| {
                truth
                    .back_project(DVec2::new(px[0], px[1]), 550.0)
                    .map(|r| (r.origin.to_array(), r.direction.to_array()))
            },
            |p| est.project(DVec3::from_array(p), 550.0).map(|q| q.to_array()),
            640,
            480,
            21,
            &[0.25, 0.5, 1.0, 2.0, 5.0],
            true,
        )
        .unwrap()
    };
    let sb = score(&brown.camera);
    let sr = score(&refr.camera);
    eprintln!(
        "brown: calib rms {:.4} px, multi-depth rms {:.4} max {:.4}",
        brown.rms_px, sb.overall_px.rms, sb.overall_px.max
    );
    for d in &sb.per_depth {
        eprintln!("  brown {} m: rms {:.4} px", d.depth_m, d.error_px.rms);
    }
    eprintln!(
        "refractive: calib rms {:.4} px, multi-depth rms {:.4} max {:.4}",
        refr.rms_px, sr.overall_px.rms, sr.overall_px.max
    );
    assert!(brown.rms_px < 0.3, "the pinhole fit's RMS {}", brown.rms_px);
    assert!(sb.overall_px.rms > 0.5, "pinhole multi-depth {}", sb.overall_px.rms);
    assert!(sr.overall_px.rms < 0.1, "refractive multi-depth {}", sr.overall_px.rms);
}

#[test]
fn dome_decentring_is_recovered() {
    let in_air = camera(Lens::Pinhole);
    let mut dome = DomePort::new(0.05, 0.008, RefractiveIndex::Bk7);
    dome.centre_offset_m = DVec3::new(0.002, -0.001, 0.003);
    let truth = in_air.clone().with_housing(Housing::DomePort(dome));
    let pts = board(9, 6, 0.04);
    let poses = poses_in_view(&truth, &pts, 12, 0.3, 1.2, 0.6, 21);
    let v = views(&truth, &pts, &poses, 0.0, 0);
    let cal =
        refractive::calibrate_dome_decentring(&v, &in_air, DomePort::new(0.05, 0.008, RefractiveIndex::Bk7), 550.0)
            .unwrap();
    let Housing::DomePort(d) = cal.camera.housing else {
        panic!()
    };
    assert!(
        d.centre_offset_m.abs_diff_eq(dome.centre_offset_m, 1e-8),
        "{:?}",
        d.centre_offset_m
    );
}

#[test]
fn random_3d_points_work_for_hall_and_faugeras() {
    let cam = camera(Lens::Pinhole);
    let mut rng = Rng::new(5);
    let pts: Vec<DVec3> = (0..20)
        .map(|_| DVec3::new(rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(-0.3, 0.3)))
        .collect();
    let pose = BoardPose {
        rotation: DVec3::new(0.1, 0.2, -0.1),
        translation: DVec3::new(0.0, 0.0, 1.1),
    };
    let v = &views(&cam, &pts, &[pose], 0.0, 0)[0];
    let ft = faugeras::calibrate(v, 640, 480).unwrap();
    assert!(rel(ft.camera.intrinsics.fx, 610.0, 1.0) < 1e-6);
    assert!(hall::calibrate(v).unwrap().rms_px < 1e-6);
    let _ = KannalaBrandt::default();
    // With the target origin at the centre of projection, A34 = t_z = 0: Hall's normalisation
    // A34 = 1 is impossible and the method must say so, not return garbage.
    let at_centre = BoardPose {
        rotation: DVec3::ZERO,
        translation: DVec3::ZERO,
    };
    let shifted: Vec<DVec3> = pts.iter().map(|p| *p + DVec3::new(0.0, 0.0, 1.1)).collect();
    let v0 = &views(&cam, &shifted, &[at_centre], 0.0, 0)[0];
    assert!(matches!(
        hall::calibrate(v0),
        Err(turbid_calib::CalibError::Degenerate { .. })
    ));
}

/// Thickness estimation (issue 6: 10 mm PMMA at 20 mm in water): from noise-free views, the
/// joint fit of distance, normal and thickness started from 15 mm at 30 mm recovers 10 mm
/// (1e-6 relative) with the rest. With 0.2 px noise on these 20 views the thickness is not
/// identifiable: its standard error exceeds the thickness itself (the axial thickness–distance
/// trade-off), which the reported standard error must say rather than hide.
#[test]
fn flat_port_thickness_is_recovered_jointly() {
    let (in_air, _, _, v) = flat_port_data(0.0);
    let start = FlatPort::new(0.03, 0.015, RefractiveIndex::Pmma);
    let cal = refractive::calibrate_flat_port(&v, &in_air, start, true, 550.0).unwrap();
    let Housing::FlatPort(p) = cal.camera.housing else {
        panic!()
    };
    let t = flat_port();
    assert!(
        rel(p.thickness_m, t.thickness_m, 1e-4) < 1e-6,
        "thickness {}",
        p.thickness_m
    );
    assert!(
        rel(p.inner_distance_m, t.inner_distance_m, 1e-3) < 1e-6,
        "d0 {}",
        p.inner_distance_m
    );
    assert!(p.normal.abs_diff_eq(t.normal, 1e-6), "normal {:?}", p.normal);
    let names: Vec<&str> = cal.parameters.iter().map(|e| e.name.as_str()).collect();
    assert_eq!(
        names,
        ["inner_distance_m", "normal_x_over_z", "normal_y_over_z", "thickness_m"]
    );

    let (in_air, _, _, v) = flat_port_data(0.2);
    let cal = refractive::calibrate_flat_port(&v, &in_air, start, true, 550.0).unwrap();
    let th = &cal.parameters[3];
    eprintln!(
        "thickness with 0.2 px noise: {:.4} ± {:.1} mm (truth 10 mm); rms {:.3} px",
        1e3 * th.value,
        1e3 * th.standard_error,
        cal.rms_px
    );
    assert!(
        th.standard_error.is_finite() && th.standard_error > t.thickness_m,
        "{th:?}"
    );
    assert!(
        th.value >= 0.0 && (th.value - t.thickness_m).abs() < 3.0 * th.standard_error,
        "{th:?}"
    );
}
