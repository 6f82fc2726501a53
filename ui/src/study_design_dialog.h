#pragma once
// The study design dialog (docs/study-design.md): the study's protocol,
// layout, agent preset, human–human partner, subjects, order of conditions and
// seed, written to a design file. Saving checks the design as loading it would
// (the protocol and layout read, every subject's order possible) and names the
// field that is wrong.

#include "cotilt/app/study_design.h"

#include <QDialog>

class QComboBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QSpinBox;

namespace cotilt::ui {

class StudyDesignDialog : public QDialog {
    Q_OBJECT
public:
    explicit StudyDesignDialog(const QString& resourcesDir, QWidget* parent = nullptr);

    void setDesign(const app::StudyDesign& design);
    app::StudyDesign design() const;
    // Checks the design and writes it to `path`; false (the error shown under
    // the fields, naming the field) if it is refused or cannot be written.
    bool saveTo(const QString& path);
    QString savedPath() const { return m_savedPath; }

    QLineEdit* nameEdit() const { return m_name; }
    QComboBox* protocolBox() const { return m_protocol; }
    QComboBox* layoutBox() const { return m_layout; }
    QComboBox* presetBox() const { return m_preset; }
    QComboBox* partnerBox() const { return m_partner; }
    QSpinBox* subjectsBox() const { return m_subjects; }
    QComboBox* orderBox() const { return m_order; }
    QSpinBox* seedBox() const { return m_seed; }
    QLabel* errorLabel() const { return m_error; }
    QPushButton* saveButton() const { return m_save; }

    // What loading the design would refuse, naming the field; empty if nothing.
    static QString check(const app::StudyDesign& design, const QString& resourcesDir,
                         const QString& source);

private:
    QString m_resourcesDir;
    QString m_savedPath;
    QLineEdit* m_name;
    QComboBox* m_protocol;
    QComboBox* m_layout;
    QComboBox* m_preset;
    QComboBox* m_partner;
    QSpinBox* m_subjects;
    QComboBox* m_order;
    QSpinBox* m_seed;
    QLabel* m_error;
    QPushButton* m_save;
};

} // namespace cotilt::ui
