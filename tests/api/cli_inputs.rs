//! `spinaxis elements import` and `spinaxis space-weather import` on a store: what the
//! API takes, from files; a bad file names the file and the line, row or column, and
//! writes nothing.

use spinaxis::store::Store;

use crate::support::bin::spinaxis;
use crate::support::server::temp_db;

const ISS: &str = "ISS (ZARYA)
1 25544U 98067A   08264.51782528 -.00002182  00000-0 -11606-4 0  2927
2 25544  51.6416 247.4627 0006703 130.5360 325.0288 15.72125391563537
";

const SW: &str = "DATE,BSRT,ND,KP1,KP2,KP3,KP4,KP5,KP6,KP7,KP8,KP_SUM,AP1,AP2,AP3,AP4,AP5,AP6,AP7,AP8,AP_AVG,CP,C9,ISN,F10.7_OBS,F10.7_ADJ,F10.7_DATA_TYPE,F10.7_OBS_CENTER81,F10.7_OBS_LAST81,F10.7_ADJ_CENTER81,F10.7_ADJ_LAST81
2008-09-20,2385,13,3,7,3,0,3,3,3,8,30,2,3,2,0,2,2,2,3,2,0.0,0,0,67.5,68.6,OBS,68.4,67.9,69.6,69.1
";

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn element_sets_and_space_weather_from_files() {
    let (dir, db) = temp_db();
    // A store with the bundled satellites, as the server leaves it.
    let settings = spinaxis::config::Settings::for_db(db.clone());
    let store = spinaxis::api::open_store(&settings).await.unwrap();
    // The ISS's sets belong to a satellite of its NORAD id (25544).
    let mut iss = store.get_satellite("SCD1").await.unwrap();
    iss.name = "ISS".into();
    iss.norad_id = Some(25544);
    iss.international_designator = None;
    store.create_satellite(&iss).await.unwrap();
    store.close().await;
    let db_arg = db.to_str().unwrap();
    let tle = dir.path().join("iss.tle");
    let bad = dir.path().join("bad.tle");
    std::fs::write(&tle, ISS).unwrap();
    std::fs::write(&bad, ISS.replace("563537", "563538")).unwrap();

    let out = spinaxis(&[
        "elements",
        "import",
        "--db",
        db_arg,
        "--satellite",
        "SCD1",
        bad.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(
        e.contains("bad.tle") && e.contains("line 3") && e.contains("checksum"),
        "{e}"
    );
    // Another object's set: SCD1 is NORAD 22490.
    let import_to = |satellite: &str| {
        spinaxis(&[
            "elements",
            "import",
            "--db",
            db_arg,
            "--satellite",
            satellite,
            tle.to_str().unwrap(),
        ])
    };
    let out = import_to("SCD1");
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(
        e.contains("element set 1 is of NORAD id 25544, the satellite's is 22490"),
        "{e}"
    );
    let out = import_to("ISS");
    assert!(out.status.success(), "{}", stderr(&out));
    let out = spinaxis(&["elements", "list", "--db", db_arg, "--satellite", "ISS"]);
    let listed = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        listed.contains("2008-09-20T12:25:40") && listed.contains("cli:iss.tle"),
        "{listed}"
    );
    // A set is deleted by its epoch as `list` prints it; a second delete finds none.
    let epoch = listed
        .lines()
        .nth(1)
        .and_then(|l| l.split('\t').next())
        .expect("an epoch")
        .to_owned();
    let delete = || {
        spinaxis(&[
            "elements",
            "delete",
            "--db",
            db_arg,
            "--satellite",
            "ISS",
            "--epoch",
            &epoch,
        ])
    };
    let out = delete();
    assert!(out.status.success(), "{}", stderr(&out));
    let said = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        said.contains(&format!("ISS: element set of epoch {epoch} deleted")),
        "{said}"
    );
    let out = delete();
    assert!(!out.status.success());
    assert!(stderr(&out).contains("not found"), "{}", stderr(&out));
    let out = import_to("ISS");
    assert!(out.status.success(), "{}", stderr(&out));

    let sw = dir.path().join("SW-All.csv");
    let sw_bad = dir.path().join("SW-bad.csv");
    std::fs::write(&sw, SW).unwrap();
    std::fs::write(&sw_bad, SW.replace(",67.5,", ",-1,")).unwrap();
    // A mistyped database path is an error, not a new database beside the real one.
    let typo = dir.path().join("typo.db");
    let out = spinaxis(&[
        "space-weather",
        "import",
        sw.to_str().unwrap(),
        "--db",
        typo.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("no database at"), "{}", stderr(&out));
    assert!(!typo.exists(), "no database was created");
    let out = spinaxis(&[
        "space-weather",
        "import",
        sw_bad.to_str().unwrap(),
        "--db",
        db_arg,
    ]);
    assert!(!out.status.success());
    let e = stderr(&out);
    assert!(e.contains("row 1") && e.contains("F10.7_OBS"), "{e}");
    let out = spinaxis(&[
        "space-weather",
        "import",
        sw.to_str().unwrap(),
        "--db",
        db_arg,
    ]);
    assert!(out.status.success(), "{}", stderr(&out));

    let store = Store::open(&db).await.unwrap();
    assert_eq!(store.list_element_sets("SCD1").await.unwrap().len(), 0);
    assert_eq!(store.list_element_sets("ISS").await.unwrap().len(), 1);
    let day = store
        .list_space_weather()
        .await
        .unwrap()
        .into_iter()
        .find(|d| d.date.to_string() == "2008-09-20")
        .expect("imported day");
    assert_eq!((day.f107_sfu, day.f107_81d_sfu), (67.5, 68.4));
    assert!((day.kp - 30.0 / 80.0).abs() < 1e-12);
    store.close().await;
}
