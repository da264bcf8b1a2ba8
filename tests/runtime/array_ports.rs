//! Array ports on the hardware side: each element is its own port, bound element by element (a
//! list of resources for a whole array, or one `[[bind]]` per element); the schema hash covers
//! the element count.

use spinal_compiler::layout::Layout;
use spinal_compiler::pipeline::{Options, compile_str};
use spinal_runtime::bind::{BindEntry, bind};
use spinal_runtime::hal::Hardware;
use spinal_runtime::mock::MockRobot;
use spinal_runtime::run::Runner;

use super::{circuit, lockstep};

const QUAD: &str = "circuit Quad {
    input hip[4] = 0 { unit \"rad\", range -3..3 }
    param k = 1 { unit \"N*m/rad\" }
    output torque[i in 0..4] = -k * hip[i] + 0.01 * i { unit \"N*m\", limit -4..4, mode effort }
}";

#[test]
fn a_whole_array_port_binds_to_a_list_of_resources() {
    let mut c = circuit(QUAD);
    let mut hw = MockRobot::new(4, 5.0);
    hw.keep_history = true;
    for (k, j) in hw.joints.iter_mut().enumerate() {
        j.q = 0.1 * (k + 1) as f64;
    }
    // hip[k] reads joint 3-k (the list's order, not the resources'), scaled by 2 (every element).
    let mut hips = BindEntry::array(
        "hip",
        &["j3/position", "j2/position", "j1/position", "j0/position"],
    );
    hips.scale = 2.0;
    let entries = [
        hips,
        BindEntry::array(
            "torque",
            &["j0/effort", "j1/effort", "j2/effort", "j3/effort"],
        ),
    ];
    let binding = bind(c.inputs(), c.outputs(), hw.describe(), &entries).expect("binding");
    let names = |rs: &[spinal_runtime::bind::Bound]| {
        rs.iter()
            .map(|b| hw.describe()[b.resource].name.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(
        names(&binding.inputs),
        ["j3/position", "j2/position", "j1/position", "j0/position"]
    );
    assert_eq!(
        names(&binding.outputs),
        ["j0/effort", "j1/effort", "j2/effort", "j3/effort"]
    );
    assert!(binding.inputs.iter().all(|b| b.scale == 2.0));
    let mut r = Runner::new(c.as_mut(), &mut hw, binding, lockstep(1)).expect("runner");
    let report = r.run(&|| false, &mut |_, _, _, _| {});
    drop(r);
    assert!(report.fault.is_none(), "{report}");
    // torque[k] = -2 q[3-k] + 0.01 k, to joint k.
    let want: Vec<f64> = (0..4)
        .map(|k| -2.0 * (0.1 * (4 - k) as f64) + 0.01 * k as f64)
        .collect();
    assert_eq!(hw.written, vec![want]);
}

#[test]
fn array_ports_bind_element_by_element_too() {
    // One [[bind]] per element, in any order; a scalar port beside them keeps the old form.
    let c = circuit(
        "circuit Q { input hip[2] = 0  input theta = 0
                     output torque[i in 0..2] = hip[i] - theta { mode effort } }",
    );
    let hw = MockRobot::new(3, 5.0);
    let entries = [
        BindEntry::new("hip[1]", "j0/position"),
        BindEntry::new("hip[0]", "j1/position"),
        BindEntry::new("theta", "j2/position"),
        BindEntry::new("torque[0]", "j0/effort"),
        BindEntry::new("torque[1]", "j1/effort"),
    ];
    let b = bind(c.inputs(), c.outputs(), hw.describe(), &entries).expect("binding");
    let res: Vec<usize> = b.inputs.iter().map(|b| b.resource).collect();
    assert_eq!(res, [3, 0, 6], "hip[0] = j1, hip[1] = j0, theta = j2");
}

#[test]
fn array_port_binding_errors_say_what_fits() {
    let c = circuit(QUAD);
    let hw = MockRobot::new(4, 5.0);
    let errors = |entries: &[BindEntry]| {
        bind(c.inputs(), c.outputs(), hw.describe(), entries)
            .unwrap_err()
            .join("\n")
    };
    let efforts = BindEntry::array(
        "torque",
        &["j0/effort", "j1/effort", "j2/effort", "j3/effort"],
    );
    // The count must match.
    let text = errors(&[
        BindEntry::array("hip", &["j0/position", "j1/position", "j2/position"]),
        efforts.clone(),
    ]);
    assert!(
        text.contains(
            "input `hip` has 4 elements (`hip[0]` to `hip[3]`) but `resource` lists 3: give one resource per element, in index order"
        ),
        "{text}"
    );
    assert!(
        text.contains("port `hip` (`hip[0]` to `hip[3]`) is not bound to any resource"),
        "reported once for the array: {text}"
    );
    // One resource for a whole array; a list for one element.
    let text = errors(&[
        BindEntry::new("hip", "j0/position"),
        BindEntry::array("torque[1]", &["j1/effort"]),
    ]);
    assert!(
        text.contains("input `hip` is an array of 4 ports (`hip[0]` to `hip[3]`); bind it to a list of 4 resources (`resource = [\"j0/position\", ...]`) or bind each element (`port = \"hip[0]\"`)"),
        "{text}"
    );
    assert!(
        text.contains("port `torque[1]` is one element of an array port; `resource` must be one name, not a list of 1"),
        "{text}"
    );
    // A whole array and one of its elements: that element is bound twice. A list entry names
    // the element in its errors.
    let text = errors(&[
        BindEntry::array(
            "hip",
            &["j0/position", "j1/position", "j2/position", "j9/position"],
        ),
        BindEntry::new("hip[2]", "j2/velocity"),
        efforts,
    ]);
    assert!(text.contains("input `hip[2]` is bound twice"), "{text}");
    assert!(
        text.contains("port `hip[3]`: unknown resource `j9/position`; did you mean `j0/position`?"),
        "{text}"
    );
    assert!(text.contains("port `hip[3]` is not bound"), "{text}");
    // An unknown port lists an array once, with its length.
    let text = errors(&[BindEntry::new("hips", "j0/position")]);
    assert!(
        text.contains("unknown port `hips`; did you mean `hip`? valid: hip[0..4], torque[0..4]"),
        "{text}"
    );
    let text = errors(&[BindEntry::new("hip[4]", "j0/position")]);
    assert!(
        text.contains("unknown port `hip[4]`; did you mean `hip[0]`?"),
        "{text}"
    );
}

#[test]
fn the_schema_hash_covers_array_lengths() {
    let hash = |src: &str| {
        let c = compile_str("s.circuit", src, &Options::default()).unwrap();
        let l = Layout::new(&c.checked, &[]);
        let names: Vec<String> = l
            .inputs
            .iter()
            .chain(&l.outputs)
            .map(|p| p.name.clone())
            .collect();
        (spinal_runtime::schema_hash(&l.inputs, &l.outputs), names)
    };
    let (x3, n3) = hash("circuit A { input x[3] = 0  output y = x[0] }");
    let (x4, n4) = hash("circuit A { input x[4] = 0  output y = x[0] }");
    assert_eq!(n3, ["x[0]", "x[1]", "x[2]", "y"]);
    assert_eq!(n4, ["x[0]", "x[1]", "x[2]", "x[3]", "y"]);
    assert_ne!(
        x3, x4,
        "a robot built for x[3] must not talk to a circuit with x[4]"
    );
    // Output arrays too, and an element is not a scalar port of another name.
    let (o2, _) = hash("circuit A { input x = 0  output y[2] = x }");
    let (o3, _) = hash("circuit A { input x = 0  output y[3] = x }");
    let (scalars, _) = hash("circuit A { input x = 0  output y0 = x  output y1 = x }");
    assert_ne!(o2, o3);
    assert_ne!(o2, scalars);
    // The same declarations hash the same, whichever form declared them.
    let (named, _) = hash("circuit A { input x[i in 0..3] = 0.5 * i  output y = x[0] }");
    assert_eq!(named, x3);
}

#[test]
fn spinal_drive_binds_array_ports_from_the_manifest() {
    let dir = crate::support::scratch_dir("array-drive");
    let rec = dir.join("rec.csv");
    let drive = |binding: &std::path::Path| {
        crate::support::cli(&[
            "drive",
            "examples/quad.circuit",
            "--binding",
            binding.to_str().unwrap(),
            "--duration",
            "0.1",
            "--lockstep",
            "--record",
            rec.to_str().unwrap(),
        ])
    };
    let example = crate::support::root().join("examples/quad.toml");
    let (code, out, err) = drive(&example);
    assert_eq!(code, 0, "{out}\n{err}");
    assert!(out.contains("fault        none"), "{out}");
    let text = std::fs::read_to_string(&rec).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("tick,t,hip[0],hip[1],hip[2],hip[3],torque[0],torque[1],torque[2],torque[3]")
    );
    // The legs start in a trot: diagonal commands equal, neighbours' opposite.
    let first: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|f| f.parse().unwrap())
        .collect();
    assert_eq!(&first[6..], &[-0.1, 0.1, -0.1, 0.1]);
    // Three resources for four hips: refused before anything moves, naming the count.
    let short = dir.join("short.toml");
    let manifest = std::fs::read_to_string(&example)
        .unwrap()
        .replace(", \"j3/position\"]", "]");
    std::fs::write(&short, manifest).unwrap();
    let (code, _, err) = drive(&short);
    assert_eq!(code, 1);
    assert!(
        err.contains("nothing was started")
            && err.contains(
                "input `hip` has 4 elements (`hip[0]` to `hip[3]`) but `resource` lists 3"
            ),
        "{err}"
    );
    // A resource that is neither a name nor a list: a manifest error.
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "backend = \"mock\"\n[[bind]]\nport = \"hip\"\nresource = 3\n",
    )
    .unwrap();
    let (code, _, err) = drive(&bad);
    assert_eq!(code, 1);
    assert!(
        err.contains(
            "expected a resource name, or a list of names (one per element of an array port)"
        ),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
