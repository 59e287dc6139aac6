//! The summary's answers to the assignment's questions (`../shared/seed/assignment-fr.txt`):
//! each question with the first sentences of the answer that its detail page computed from the
//! data, the page's figure, and a link to the page. The sentences are lifted from the pages, not
//! written twice, so the summary cannot drift from the details.

use super::Page;

/// One of the assignment's questions and where its answer is on the detail pages.
struct Question {
    /// The assignment's section.
    section: &'static str,
    /// The question, in English.
    ask: &'static str,
    /// The detail page that answers it.
    page: &'static str,
    /// The paragraphs (or list items) of the page that hold the answer, by how they begin, in
    /// the order given, each cut to at most this many sentences.
    lift: &'static [(&'static str, usize)],
    /// The first figure of the page whose path holds one of these, in this order.
    figures: &'static [&'static str],
}

const QUESTIONS: &[Question] = &[
    Question {
        section: "4.2",
        ask: "Is version 2 (N/2 threads, two rows each) really faster than version 1? Why? \
              How would one avoid the problem?",
        page: "family-collision.md",
        lift: &[
            ("**Answer:", 2),
            ("**Why.**", 1),
            ("**How to avoid the problem.**", 1),
        ],
        figures: &["figures/collision-devices"],
    },
    Question {
        section: "4.3",
        ask: "How do the three versions compare with many atoms, and what does version 3's \
              workgroup memory bring?",
        page: "family-collision.md",
        lift: &[
            ("**v3 against v1.**", 1),
            ("**What the ablation shows.**", 1),
        ],
        figures: &[
            "figures/collision-throughput-nvidia",
            "figures/collision-throughput",
        ],
    },
    Question {
        section: "6",
        ask: "What do elastic collisions (the rotation method) cost beside detection alone?",
        page: "family-collision-response.md",
        lift: &[("**Summary.** At N", 1)],
        figures: &["figures/collision-response-devices"],
    },
    Question {
        section: "7",
        ask: "With collisions implemented, can the repulsive (σ/d)^12 term be left out?",
        page: "studies.md",
        lift: &[
            ("- With elastic collisions the closest approach", 1),
            ("- Every sample stays", 1),
        ],
        figures: &["figures/study-lj-attraction"],
    },
    Question {
        section: "7.2",
        ask: "Does the symmetric version with atomics (N(N − 1)/2 interactions) beat version 1?",
        page: "family-lj.md",
        lift: &[
            ("**Does lj-v2 beat lj-v1?", 2),
            ("**What the atomics cost.**", 1),
        ],
        figures: &["figures/lj-devices"],
    },
];

/// The first `k` sentences of `line`: a sentence ends at ". " (numbers such as 2.13 have no
/// space after their point).
fn sentences(line: &str, k: usize) -> &str {
    let mut end = 0;
    for _ in 0..k {
        match line[end..].find(". ") {
            Some(i) => end += i + 1,
            None => return line,
        }
    }
    &line[..end]
}

/// The section "The assignment's questions" of the summary, from the detail pages.
pub(super) fn write_section(s: &mut String, details: &[(Page, String)]) {
    s.push_str("## The assignment's questions\n\n");
    s.push_str(
        "Each answer is the start of what its page computed from the data; the page has the \
         tables, every device and the method.\n\n",
    );
    for q in QUESTIONS {
        let _ = std::fmt::Write::write_fmt(s, format_args!("**§{}. {}**\n\n", q.section, q.ask));
        let Some((page, title)) = details.iter().find(|(p, _)| p.file == q.page) else {
            s.push_str("Not measured yet: the data has nothing for this question.\n\n");
            continue;
        };
        let lines: Vec<&str> = page.text.lines().collect();
        let mut found = false;
        let mut in_list = false;
        for &(start, k) in q.lift {
            let Some(at) = lines.iter().position(|l| l.starts_with(start)) else {
                continue;
            };
            found = true;
            let item = start.starts_with("- ");
            if in_list && !item {
                s.push('\n');
            }
            let lifted = sentences(lines[at], k);
            s.push_str(lifted);
            s.push('\n');
            in_list = item;
            if !item {
                s.push('\n');
            }
            // A paragraph that leads into a list brings the list.
            if lifted.ends_with(':') {
                let rest = lines[at + 1..].iter().skip_while(|l| l.is_empty());
                for l in rest.take_while(|l| l.starts_with("- ")) {
                    s.push_str(l);
                    s.push('\n');
                }
                s.push('\n');
            }
        }
        if in_list {
            s.push('\n');
        }
        if !found {
            s.push_str("Not answered yet: the page has no answer to it from the data.\n\n");
        }
        let figure = q
            .figures
            .iter()
            .find_map(|f| lines.iter().find(|l| l.starts_with("![") && l.contains(f)));
        if let Some(img) = figure {
            s.push_str(img);
            s.push_str("\n\n");
        }
        let _ = std::fmt::Write::write_fmt(
            s,
            format_args!("Details: [{}]({}).\n\n", title.replace('`', ""), page.file),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sentences_end_at_a_point_and_a_space_not_inside_numbers() {
        let line = "**Answer: no.** v1 / v2 is 0.92 at N = 2^19. It is 1.12 at 2^13. Last.";
        assert_eq!(
            sentences(line, 1),
            "**Answer: no.** v1 / v2 is 0.92 at N = 2^19."
        );
        assert_eq!(
            sentences(line, 2),
            "**Answer: no.** v1 / v2 is 0.92 at N = 2^19. It is 1.12 at 2^13."
        );
        assert_eq!(sentences(line, 9), line);
    }

    /// The committed pages hold every paragraph that a question lifts, so a change of a page's
    /// wording cannot drop an answer from the summary unnoticed.
    #[test]
    fn the_committed_pages_hold_every_lifted_paragraph() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../report");
        for q in QUESTIONS {
            let text = std::fs::read_to_string(dir.join(q.page)).unwrap();
            for (start, _) in q.lift {
                assert!(
                    text.lines().any(|l| l.starts_with(start)),
                    "report/{} has no line starting {start:?} (§{})",
                    q.page,
                    q.section
                );
            }
            assert!(
                q.figures.iter().any(|f| text.contains(f)),
                "report/{} has no figure for §{}",
                q.page,
                q.section
            );
        }
    }

    #[test]
    fn answers_are_lifted_from_their_page_and_missing_ones_are_said() {
        let page = Page {
            file: "family-lj.md".into(),
            text: "# Family `lj`\n\n![lj](figures/lj-devices.svg)\n\n**Does lj-v2 beat lj-v1? \
                   No:** at no N. More.\n\n**What the atomics cost.** Nothing. Really.\n"
                .into(),
        };
        let mut s = String::new();
        write_section(&mut s, &[(page, "Family `lj`".into())]);
        assert!(
            s.contains(
                "**§7.2. Does the symmetric version with atomics (N(N − 1)/2 interactions) beat \
             version 1?**\n\n**Does lj-v2 beat lj-v1? No:** at no N. More.\n\n**What the \
             atomics cost.** Nothing.\n\n![lj](figures/lj-devices.svg)\n\nDetails: [Family \
             lj](family-lj.md)."
            ),
            "{s}"
        );
        // The collision pages are absent here.
        assert_eq!(s.matches("Not measured yet").count(), 4, "{s}");
        // A lead-in ending with ':' brings its list; a page without the answer says so.
        let page = Page {
            file: "family-collision.md".into(),
            text: "**How to avoid the problem.** Balance the work:\n\n- one\n- two\n\nAfter.\n"
                .into(),
        };
        let mut s = String::new();
        write_section(&mut s, &[(page, "Family collision".into())]);
        assert!(s.contains("Balance the work:\n\n- one\n- two\n\n"), "{s}");
        assert!(!s.contains("After."), "{s}");
        assert!(
            s.contains("Not answered yet"),
            "§4.3 has no answer on this page: {s}"
        );
    }
}
