#pragma once
// Helpers the engine's and the rig's tests share: the shipped paper layout,
// a study with a subject, and a partner the test scripts (a constant command, a command per call or
// per step, a hook at a chosen call). Header-only; needs cotilt_app and
// COTILT_RESOURCES_DIR (every cotilt_add_test defines it).

#include "cotilt/app/partner.h"
#include "cotilt/app/session_choice.h"
#include "cotilt/app/study_database.h"
#include "cotilt/sim/layout.h"

#include <QString>
#include <QStringList>

#include <atomic>
#include <functional>
#include <memory>

namespace cotilt::testing {

// The shipped paper layout (resources/layouts/paper.json).
inline sim::Layout paperLayout() {
    return sim::loadShippedLayout("paper", COTILT_RESOURCES_DIR);
}

// Adds subject `code` to the study `dbPath` (created if missing); its id.
inline qint64 addSubject(const QString& dbPath, const QString& code = QStringLiteral("S01")) {
    app::StudyDatabase db(dbPath);
    app::SubjectRecord r;
    r.code = code;
    return db.addSubject(r).id;
}

// The types of the events recorded for session `id`, in order.
inline QStringList eventTypes(const QString& dbPath, qint64 id) {
    QStringList types;
    for (const app::EventRecord& e : app::StudyDatabase(dbPath).events(id))
        types << e.type;
    return types;
}

// The field of the SettingError `f` throws ("" when it throws none), and its what().
inline QString refusedField(const std::function<void()>& f, QString* message = nullptr) {
    try {
        f();
    } catch (const app::SettingError& e) {
        if (message)
            *message = QString::fromUtf8(e.what());
        return e.field();
    }
    return {};
}

// A partner whose command the test writes: commandAt(call, step), where call
// counts this partner's questions from 0 (over episodes) and step is the
// episode's step; onCall(call) runs first. It counts finished episodes in
// `trials`. Questions may come from the loop's thread.
class ScriptedPartner : public app::Partner {
public:
    explicit ScriptedPartner(QString name = QStringLiteral("scripted"),
                             app::TrayAxis axis = app::TrayAxis::Y)
        : m_name(std::move(name))
        , m_axis(axis) {}
    // Always `value`.
    static std::shared_ptr<ScriptedPartner> constant(double value,
                                                     app::TrayAxis axis = app::TrayAxis::Y,
                                                     QString name = QStringLiteral("constant")) {
        auto p = std::make_shared<ScriptedPartner>(std::move(name), axis);
        p->commandAt = [value](int, int) { return value; };
        return p;
    }

    std::function<double(int call, int step)> commandAt = [](int, int) { return 0.0; };
    std::function<void(int call)> onCall;
    int trials = 0;

    QString name() const override { return m_name; }
    app::TrayAxis axis() const override { return m_axis; }
    double command(const sim::Observation&, int step) override {
        const int call = m_calls++;
        if (onCall)
            onCall(call);
        return commandAt(call, step);
    }
    void endEpisode(bool) override { ++trials; }
    int calls() const { return m_calls; }

private:
    QString m_name;
    app::TrayAxis m_axis;
    std::atomic<int> m_calls{0};
};

} // namespace cotilt::testing
